# Two entry points: `make demo` and `make test`. Both create .venv and install the pinned stack
# (ranges in pyproject.toml, exact versions in constraints.txt).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# SLOW=1 (set by .ci/run) also runs the slow physics, planning and browser tests
SLOW ?= 0

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip==25.3
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev]'
	touch $(STAMP)

DEMO_STANCE := left_hand=6,right_hand=6,left_foot=2,right_foot=2

demo: $(STAMP)
	$(BIN)/rung check examples/ladder_four_point.json
	mkdir -p out
	$(BIN)/rung pose --stance "$(DEMO_STANCE)" --candidates 2 --out out/demo_pose.json
	$(BIN)/rung hold --pose out/demo_pose.json --seconds 1 --plot out/demo_hold.png

test: $(STAMP)
	$(BIN)/ruff check .
ifeq ($(SLOW),1)
	tools/install_chromium.sh
	RUNG_SLOW=1 $(BIN)/python -m pytest
else
	$(BIN)/python -m pytest
endif

bench: $(STAMP)
	$(BIN)/rung bench stability

clean:
	rm -rf $(VENV) build *.egg-info
