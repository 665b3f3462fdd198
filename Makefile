# Two commands on a fresh machine: `make run` (install and start the app) and `make test`
# (install test dependencies and run the whole suite). Everything else is a helper of those two.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
DATA   ?= data
HOST   ?= 127.0.0.1
PORT   ?= 8000

.PHONY: run test test-fast test-js install install-test lint typecheck pytest bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

# The install compiles the simulator's hot path (native-modules.txt) with mypyc, in place; it
# runs again when one of those sources changes, so tests never run a stale build.
NATIVE := $(shell cat native-modules.txt)

$(VENV)/.installed: pyproject.toml setup.py native-modules.txt $(NATIVE) | $(BIN)/python
	$(BIN)/pip install -q -e .
	touch $@

# The test group only: `pip install -e .[test]` would build the project a second time.
$(VENV)/.installed-test: pyproject.toml $(VENV)/.installed
	$(BIN)/python scripts/extra-requirements.py test > $(VENV)/requirements-test.txt
	$(BIN)/pip install -q -r $(VENV)/requirements-test.txt
	touch $@

node_modules/.installed: package.json $(wildcard package-lock.json)
	if [ -f package-lock.json ]; then npm ci --no-audit --no-fund; else npm install --no-audit --no-fund; fi
	touch $@

install: $(VENV)/.installed node_modules/.installed

install-test: install $(VENV)/.installed-test
	bash scripts/ensure-chromium.sh

run: install
	$(BIN)/weed serve --host $(HOST) --port $(PORT) --data $(DATA)

# ESLint (eslint.config.js) on the browser modules and their node tests; --cache keeps a re-run
# to the files that changed.
lint: $(VENV)/.installed-test node_modules/.installed
	$(BIN)/ruff check weed_core app tests bench scripts setup.py
	$(BIN)/ruff format --check weed_core app tests bench scripts setup.py
	node_modules/.bin/eslint --cache --cache-location node_modules/.cache/eslint/ .

# The browser's pure modules under Node alone (pytest runs them too: tests/js/test_node.py).
test-js: node_modules/.installed
	node --test tests/js/

typecheck: $(VENV)/.installed-test
	$(BIN)/mypy weed_core app

pytest: install-test
	$(BIN)/python -m pytest

test: install-test lint typecheck pytest

# For development: everything but the tests marked slow or browser (CI runs the whole suite).
test-fast: install-test
	$(BIN)/python -m pytest -m "not slow and not browser"

bench: install
	for f in bench/bench_*.py; do echo "== $$f"; $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) node_modules .pytest_cache .mypy_cache .ruff_cache build weed_core/_native_build.json
	find weed_core -name "*.so" -delete; rm -f weed_core_native__mypyc*.so
