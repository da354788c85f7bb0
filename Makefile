# The two commands: `make demo` and `make test`. Both create .venv first.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
PYTEST_ARGS ?=
# pytest-xdist workers, one per core; a test module runs whole on one worker, and each
# worker's ROS graphs take their own ROS_DOMAIN_IDs (test/ros_process.py). The realtime
# tests (on the wall clock) run after them, alone (exit 5 of pytest: none selected).
TEST_WORKERS ?= auto

.PHONY: venv test demo bench clean

venv: $(STAMP)

# The install prints a line per step and pip's own line per package (about a minute and a
# half on a fresh clone: numpy, scipy, matplotlib, dask, pyarrow, rclpy and its messages).
$(STAMP): requirements.txt setup.py setup.cfg package.xml
	@echo 'make: 1/4 creating the virtual environment $(VENV)'
	$(PYTHON) -m venv $(VENV)
	@echo 'make: 2/4 pip itself'
	$(BIN)/pip install --quiet --upgrade 'pip==26.3'
	@echo 'make: 3/4 the requirements (requirements.txt), one line per package'
	$(BIN)/pip install --progress-bar off -r requirements.txt
	@echo 'make: 4/4 the package itself (editable)'
	$(BIN)/pip install --quiet --no-deps --no-build-isolation -e .
	touch $(STAMP)
	@echo 'make: $(VENV) ready'

# PYTHONDONTWRITEBYTECODE empty (Python's default, whatever the caller's environment says):
# the first process to import a module of the package (or pytest, a test module) writes its
# bytecode, and the several hundred node and command processes of the run read it instead
# of compiling the package's source each (0.15 s of CPU a node process here).
test: $(STAMP)
	PYTHONDONTWRITEBYTECODE= SUSPENSION_TESTS=others $(BIN)/python -m pytest \
		-n $(TEST_WORKERS) --dist loadfile $(PYTEST_ARGS) || [ $$? -eq 5 ]
	PYTHONDONTWRITEBYTECODE= SUSPENSION_TESTS=realtime $(BIN)/python -m pytest \
		$(PYTEST_ARGS) || [ $$? -eq 5 ]

demo: $(STAMP)
	$(BIN)/suspension demo --out out/demo
	rm -rf out/demo/graph
	$(BIN)/suspension bringup config/paper_bump.yaml --mode both --log-dir out/demo/graph \
		--record out/demo/graph/bag --summary out/demo/graph/summary.json
	$(BIN)/suspension report out/demo/graph/bag_passive out/demo/graph/bag_active \
		--out out/demo/report

bench: $(STAMP)
	$(BIN)/python bench/run_all.py

clean:
	rm -rf $(VENV) build install log out .pytest_cache
