"""The integrated R2 diagram: plant, Multi-Loop controllers and RoboDyn, from one config."""

from r2_drake.station.builder import Station, add_station, build_station
from r2_drake.station.config import StationConfig, load_station_config

__all__ = ["Station", "StationConfig", "add_station", "build_station", "load_station_config"]
