# stanceplan: the two commands of the README.
#   make demo   - create .venv and install on first use, then run the main job
#   make test   - same set-up, then run the whole test suite
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test lint bench clean chromium

$(STAMP): pyproject.toml constraints.txt
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[dev]'
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/stanceplan plan climber-wall --time-limit 300 --seed 1 \
		--out results/demo/plan.json --plot results/demo/cm_track.png \
		--html results/demo/plan.html
	$(BIN)/stanceplan verify results/demo/plan.json --scenario climber-wall
	$(BIN)/stanceplan region experiments/stances/tripod_steep.json --linearized 6 \
		--json results/demo/region.json --plot results/demo/region.png
	@echo "open $(CURDIR)/results/demo/plan.html in a browser to watch the plan"

# The tests run in parallel, one process per core (at most four: pytest-xdist).
test: $(STAMP) chromium
	$(BIN)/python -m pytest -n auto --maxprocesses 4

# The browser tests render Meshcat pages in Debian's chromium (installed when missing, as root).
chromium:
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium \
		 >/dev/null) || echo "chromium not installed: browser tests will be skipped"; }

lint: $(STAMP)
	$(BIN)/ruff check equilibrium robots planner experiments tests
	$(BIN)/mypy

bench: $(STAMP)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[dev,bench]'
	$(BIN)/python -m experiments.bench_equilibrium --out results/bench
	$(BIN)/python -m experiments.bench_robots --out results/bench

clean:
	rm -rf $(VENV) results .pytest_cache .mypy_cache .ruff_cache .hypothesis
