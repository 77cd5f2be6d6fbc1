# Two entry points: `make demo` and `make test`. Both create .venv and install the pinned stack
# (ranges in pyproject.toml, exact versions in constraints.txt).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# SLOW=1 (set by .ci/run) also runs the slow physics, planning and browser tests
SLOW ?= 0
# Test files run on every core (pytest-xdist); a file stays on one worker, so its module
# fixtures (planned climbs, loaded scenes) are built once. JOBS=1 runs them in one process.
JOBS ?= auto
PYTEST_PARALLEL := $(if $(filter 1,$(JOBS)),,-n $(JOBS) --dist loadfile)

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

# The main job: plan a climb of the default caged ladder, then replay the plan in PyBullet.
# The replay exits 1 when the robot does not complete the climb in physics (make reports it and
# goes on: see the README's Replay section for where planned climbs fail today).
demo: $(STAMP)
	mkdir -p out
	$(BIN)/rung plan --to-rung 4 --friction-reserve 0.8 0.9 --out out/demo_plan.json
	-$(BIN)/rung replay out/demo_plan.json --plot out/demo_replay.png

test: $(STAMP)
	$(BIN)/ruff check .
ifeq ($(SLOW),1)
	tools/install_chromium.sh
	RUNG_SLOW=1 $(BIN)/python -m pytest $(PYTEST_PARALLEL) --durations=25
else
	$(BIN)/python -m pytest $(PYTEST_PARALLEL)
endif

bench: $(STAMP)
	$(BIN)/rung bench stability

clean:
	rm -rf $(VENV) build *.egg-info
