# Every target creates .venv when missing and installs the project into it first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
# Where `make demo` writes; each run gets a fresh directory so nothing is overwritten.
DEMO_OUT ?= demo-output/$(shell date +%Y%m%d-%H%M%S)

.PHONY: demo test bench figures samples accuracy lint clean-venv

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip

# One stamp per set of extras; reinstalls when pyproject.toml changes.
$(VENV)/.installed-base: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e .
	touch $@
$(VENV)/.installed-test: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[test,dask]"
	touch $@
$(VENV)/.installed-bench: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[test,dask,bench]"
	touch $@

demo: $(VENV)/.installed-base
	$(BIN)/sedtrack demo -o "$(DEMO_OUT)"

test: $(VENV)/.installed-test
	$(PY) -m pytest -q

bench: $(VENV)/.installed-bench
	$(PY) -m pytest -q tests/benchmarks --benchmark-only --benchmark-enable -p no:randomly
	$(PY) -m tests.benchmarks.report

figures: $(VENV)/.installed-base
	$(PY) -m sedtrack.figures reports

samples: $(VENV)/.installed-base
	$(PY) -m sedtrack.samples data_samples

accuracy: $(VENV)/.installed-test
	$(PY) -m sedtrack.accuracy reports

lint: $(VENV)/.installed-test
	$(BIN)/ruff check model sedtrack tests

clean-venv:
	rm -rf $(VENV)
