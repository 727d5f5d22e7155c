# rotframes: `make demo` and `make test`.  Each creates .venv if missing, installs the
# package into it (editable; with the dev and dask extras for tests), then runs.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP_DEMO := $(VENV)/.installed-demo
STAMP_TEST := $(VENV)/.installed-test

.PHONY: demo test test-slow test-viewer bench fuzz clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP_DEMO): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e .
	touch $@

$(STAMP_TEST): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[dev,dask]'
	touch $@ $(STAMP_DEMO)

demo: $(STAMP_DEMO)
	$(BIN)/rotframes demo --out demo

# the suite without the long byte-by-byte .rrd sweeps (marker ``slow``), a few minutes on 2 cores
test: $(STAMP_TEST)
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/python -m pytest -m "not slow"

# the long .rrd sweeps alone (every flip, truncation and swap decoded); CI runs them after `make test`
test-slow: $(STAMP_TEST)
	$(BIN)/python -m pytest -m slow

# every scenario in the headless Rerun viewer (needs mesa-vulkan-drivers), ~3 min
test-viewer: $(STAMP_TEST)
	ROTFRAMES_VIEWER_SWEEP=1 $(BIN)/python -m pytest tests/recorders/test_viewer.py

bench: $(STAMP_TEST)
	for f in benchmarks/*.py; do case $$f in *fuzz*) continue;; esac; $(BIN)/python $$f || exit 1; done

# coverage-guided fuzzing of the rotframes readers, then of the foreign readers (atheris);
# FUZZ_ARGS e.g. -max_total_time=600
fuzz: $(STAMP_TEST)
	$(BIN)/python -m pip install --quiet 'atheris>=2.3'
	cd $$(mktemp -d) && $(CURDIR)/$(BIN)/python $(CURDIR)/benchmarks/fuzz_readers.py $(FUZZ_ARGS)
	cd $$(mktemp -d) && $(CURDIR)/$(BIN)/python $(CURDIR)/benchmarks/fuzz_readers.py --foreign $(FUZZ_ARGS)

clean:
	rm -rf $(VENV) demo .pytest_cache .ruff_cache
