# The two commands of the front door. Both create .venv on first use and (re)install the project
# when pyproject.toml changes: `make test` installs the [test] extra (the three machines + pytest),
# `make demo` the [all] extra (ground station, onboard daemon, SIL) and compiles the GPP's numba
# kernels once (`stratos-gcs warmup`), so no plan waits for the compiler.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEMO   := $(VENV)/.demo
SRTM   ?=

.PHONY: demo test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

$(DEMO): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet -e '.[all]'
	$(BIN)/stratos-gcs warmup
	touch $@

demo: $(DEMO)
	$(BIN)/stratos-gcs demo $(if $(SRTM),--srtm-dir $(SRTM),) --out demo-out

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q -p no:cacheprovider

bench: $(STAMP)
	for b in bench/[!_]*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) demo-out build *.egg-info
