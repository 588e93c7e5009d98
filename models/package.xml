<?xml version="1.0"?>
<package format="2">
  <name>r2_drake_models</name>
  <version>0.1.0</version>
  <description>Robonaut 2 description and ISS-style world objects for r2_drake.</description>
  <maintainer email="r2_drake@example.invalid">r2_drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
