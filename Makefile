# Two entry points: `make demo` (the main job) and `make test` (the suite).
# Each creates its own virtual environment in .venv on first use.
PYTHON ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

.PHONY: demo test test-unit lint
# r2-sim exits 1 when the run finished but missed a target (its table says which): the
# demo's outputs are then written all the same, so only a crash or an interrupt fails it.
demo: $(STAMP)
	$(VENV)/bin/r2-sim climb --out out || { status=$$?; [ $$status -eq 1 ] && \
	  echo "make demo: the climb ran and wrote out/; SOME TARGETS MISSED (see the table)"; \
	  [ $$status -eq 1 ]; }

# The test classes in parallel processes, one a core (each class's setUpClass runs once, in
# its process); the closing lines are unittest's ("Ran N tests", then OK or FAILED). A hung
# test fails the suite at 30 min (tests/__init__.py prints the stacks at 15).
test: $(STAMP)
	$(VENV)/bin/ruff check .
	timeout --kill-after=30 1800 $(VENV)/bin/unittest-parallel -s tests -t . --level class -v

# Day-to-day: the unit tier only (component tests and short runs, no experiment).
test-unit: $(STAMP)
	$(VENV)/bin/python -m unittest discover -s tests/unit -t . -v

lint: $(STAMP)
	$(VENV)/bin/ruff check .
