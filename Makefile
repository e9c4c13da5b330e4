# The two set-up commands of sns-grasper: `make serve` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
# The CPU wheel of torch lies on this project's machines; pip looks there first.
WHEELS ?= /opt/wheels
PIP_FLAGS := $(if $(wildcard $(WHEELS)),--find-links $(WHEELS),)
CHROMIUM ?= /usr/bin/chromium
NPM ?= npm
# The dashboard's browser libraries (uPlot), installed from the committed lock file.
NODE_STAMP := node_modules/.package-lock.json

.PHONY: serve test lint typecheck pytest bench mutation clean system-deps

$(BIN)/grasper: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet $(PIP_FLAGS) -e '.[dev]'
	touch $@

$(NODE_STAMP): package.json package-lock.json
	$(NPM) ci --no-audit --no-fund --loglevel=error
	touch $@

# Debian's chromium for the browser tests (never a browser downloaded by a test tool).
system-deps:
	@if [ ! -x $(CHROMIUM) ]; then \
		if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
		else echo "install Debian's chromium (sudo apt-get install chromium) for the browser tests"; fi; \
	fi

serve: $(BIN)/grasper $(NODE_STAMP)
	$(BIN)/grasper serve

lint: $(BIN)/grasper
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

typecheck: $(BIN)/grasper
	$(BIN)/mypy

pytest: $(BIN)/grasper $(NODE_STAMP) system-deps
	$(BIN)/pytest

test: lint typecheck pytest

bench: $(BIN)/grasper $(NODE_STAMP)
	$(BIN)/python -m bench

# Mutation scores per module (mutmut, in a scratch copy; minutes, not part of `make test`).
mutation: $(BIN)/grasper
	$(BIN)/python -m bench.mutation $(TARGETS)

clean:
	rm -rf $(VENV) node_modules .mypy_cache .ruff_cache .pytest_cache
