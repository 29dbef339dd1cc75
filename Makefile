# Every target creates .venv when missing and installs the project into it first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
PY     := $(BIN)/python
# Where `make demo` writes; each run gets a fresh directory so nothing is overwritten.
DEMO_STAMP := $(shell date +%Y%m%d-%H%M%S)
DEMO_OUT ?= demo-output/$(DEMO_STAMP)
# One BLAS thread per process: the hot loops are small matrix products, and on a
# 2-core machine threaded BLAS contends with the process pool.
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1

.PHONY: demo progress test test-fast profile bench coverage figures samples oracle accuracy contact3d lint docs clean-venv

# $(call beat,COMMAND,WHAT): run COMMAND, printing "WHAT: still running, N s" every 10 s
# until it ends, with its exit status; so a piped `make demo` is never silent for long
# (creating the venv takes a minute on a loaded machine and prints nothing).
beat = $(1) & pid=$$!; n=0; while kill -0 $$pid 2>/dev/null; do sleep 1; n=$$((n+1)); \
	[ $$((n % 10)) -eq 0 ] && kill -0 $$pid 2>/dev/null && echo "$(2): still running, $$n s"; \
	done; wait $$pid

$(PY):
	@echo "creating $(VENV)"
	@$(call beat,$(PYTHON) -m venv $(VENV),creating $(VENV))
	$(PY) -m pip install --progress-bar off --upgrade pip

# One stamp per set of extras; reinstalls when pyproject.toml changes.
# Without -q: pip prints a line per package, so a piped `make demo` is never silent for long.
$(VENV)/.installed-base: pyproject.toml | $(PY)
	@echo "installing sedtrack and its dependencies into $(VENV) (a few minutes the first time)"
	@$(call beat,$(PY) -m pip install --progress-bar off -e .,pip install)
	touch $@
$(VENV)/.installed-test: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[test,dask]"
	touch $@
$(VENV)/.installed-bench: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[test,dask,bench]"
	touch $@
$(VENV)/.installed-lint: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[test,lint]"
	touch $@
$(VENV)/.installed-docs: pyproject.toml | $(PY)
	$(PY) -m pip install -q -e ".[docs]"
	touch $@

# The main job: track, estimate and fit every sample folder, then the batch report.
demo: $(VENV)/.installed-base
	$(BIN)/sedtrack run data_samples -o "$(DEMO_OUT)"
	@echo "open $(DEMO_OUT)/batch-report.html"

# How long a piped `make demo` stays silent, from a fresh clone of HEAD with no venv
# (reports/accuracy/progress.md; the length of a demo).
progress:
	$(PYTHON) -m tests.benchmarks.progress_report reports

# The whole suite on every core (pytest-xdist; a module's tests stay in one process, so its
# fixtures are built once).  test-fast leaves out the numerical studies marked slow.
PARALLEL := -n auto --dist loadscope
test: $(VENV)/.installed-test
	$(PY) -m pytest -q $(PARALLEL)

test-fast: $(VENV)/.installed-test
	$(PY) -m pytest -q $(PARALLEL) -m "not slow"

# Report writers, one per topic; each times its own baseline in the same run.
REPORTS := tests.benchmarks.hydrodynamics_report tests.benchmarks.contact_report \
           tests.benchmarks.contact3d_report \
           tests.benchmarks.render_report tests.benchmarks.tracking_report \
           tests.benchmarks.ensembles_report sedtrack.estimators.study \
           tests.benchmarks.startup_report tests.benchmarks.dask_report \
           tests.benchmarks.safety_report tests.benchmarks.tracking_footage_report \
           tests.benchmarks.numerics_choices_report \
           tests.benchmarks.knob_report

# Where `sedtrack run data_samples` and the install spend their time (reports/accuracy/performance.md).
profile: $(VENV)/.installed-test
	$(PY) -m tests.benchmarks.profile_report reports

bench: $(VENV)/.installed-bench
	$(PY) -m pytest -q tests/benchmarks --benchmark-only --benchmark-enable
	for m in $(REPORTS); do $(PY) -m $$m reports || exit 1; done
	$(PY) -m sedtrack.reporting.accuracy reports

# Coverage of every fit's intervals (reports/fitting/coverage.md): 200 synthetic
# experiments per fit and estimator at table level, then fit (b) on 20 rendered scenes.
# Two worker processes; about an hour in all on two cores.  First the tracked angles'
# scale bias that fit (b) is told (reports/fitting/rotation_bias.md).
coverage: $(VENV)/.installed-test
	$(PY) -m tests.benchmarks.rotation_bias_report reports
	$(PY) -m tests.benchmarks.coverage_study reports
	$(PY) -m tests.benchmarks.rendered_rotation_study reports

figures: $(VENV)/.installed-base
	$(PY) -m sedtrack.reporting.paper_figures reports
	$(PY) -m sedtrack.reporting.encounter_figures reports

# The 3D contact model against eq. (5.1) at figure 15's conditions (~8 CPU min; reports/contact3d.md).
contact3d: $(VENV)/.installed-base
	$(PY) -m sedtrack.reporting.contact3d reports

samples: $(VENV)/.installed-base
	$(PY) -m sedtrack.scenes.samples data_samples

# The collocation oracle's table for the transverse tests (~17 min, ~3.5 GB of memory).
oracle: $(VENV)/.installed-base
	$(PY) -m tests.benchmarks.transverse_oracle_table

# Joins the sections that `make bench` wrote into reports/accuracy_vs_time.md.
accuracy: $(VENV)/.installed-base
	$(PY) -m sedtrack.reporting.accuracy reports

# Style (ruff check, ruff format) and the import contracts of docs/architecture.md.
LINTED := model sedtrack tests docs setup.py
lint: $(VENV)/.installed-lint
	$(BIN)/ruff check $(LINTED)
	$(BIN)/ruff format --check $(LINTED)
	$(PY) -m tests.architecture

# The documentation as a website: docs/files.md regenerated from the code, then Sphinx with
# every warning an error.
docs: $(VENV)/.installed-docs
	$(PY) docs/make_files_md.py docs/files.md
	$(PY) -m sphinx -W --keep-going -q -b html docs docs/_build/html
	@echo "open docs/_build/html/index.html"

clean-venv:
	rm -rf $(VENV)
