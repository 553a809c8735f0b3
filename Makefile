# The two commands of the README: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
# The report test drives a real browser: Debian's chromium and its driver.
CHROMIUM ?= /usr/bin/chromium
CHROMEDRIVER ?= /usr/bin/chromedriver

.PHONY: demo test browser lint bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# PYTHONWARNINGS hides one notice only: setuptools' "Editable installation." (class
# InformationOnly, not a configuration problem), which it prints whenever an editable
# install needs an import hook because `package-dir` maps the package onto another
# folder (here `seatfit` is the repository root). Every other warning still shows.
#
# pip byte-compiles what it installs one file at a time, which is most of the install's
# time; `compileall -j 0` writes the same .pyc files on every core instead, except for
# what seatfit and its tests never import: the installed packages' own test suites
# (pandas, scipy, numpy, dask...) and pip and setuptools, a third of the files. Such a
# file, if imported after all, is compiled in memory when it is: slower, never wrong.
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install --quiet --upgrade pip
	PYTHONWARNINGS="ignore:Editable installation" $(BIN)/python -m pip install --quiet --no-compile -e ".[dev]"
	$(BIN)/python -m compileall -q -j 0 -x '/tests?/|/site-packages/(pip|setuptools)/' $(VENV)/lib
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/seatfit demo --out out

# The suite runs in TEST_WORKERS processes (pytest-xdist), a test file per process at a
# time, so that a file's module fixtures are computed once. Files are handed out in
# collection order, which tests/conftest.py sets longest first (xdist would otherwise
# reorder them by their number of tests: --no-loadscope-reorder).
TEST_WORKERS ?= 2

test: $(STAMP) browser
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile --no-loadscope-reorder --durations=25

# Installs chromium and chromium-driver from the Debian archive when either is missing
# (needs root and the network); does nothing when both are there.
browser:
	@if [ ! -x $(CHROMIUM) ] || [ ! -x $(CHROMEDRIVER) ]; then \
		echo "make: $(CHROMIUM) or $(CHROMEDRIVER) missing; installing Debian's chromium and chromium-driver"; \
		apt-get update && apt-get install -y chromium chromium-driver; \
	fi

lint: $(STAMP)
	$(BIN)/ruff check .

bench: $(STAMP)
	$(BIN)/python -m seatfit.benchmarks

clean:
	rm -rf out .pytest_cache
