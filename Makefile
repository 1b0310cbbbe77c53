# rotorlab: `make demo` and `make test` work on a machine with only python3 and make.
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python

.PHONY: demo test docs chromium fuzz results bench clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e .
# the warm-up run compiles the kernels into the on-disk cache, and says so on stderr when it
# does (a checkout with the same kernel sources may have compiled them already)
	$(VENV)/bin/rotorlab run smc-attitude --duration 0.01 --no-plots --out $(VENV)/warmup > /dev/null
	touch $@

$(VENV)/.installed-test: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[test]'
	touch $@

demo: $(VENV)/.installed
	$(VENV)/bin/rotorlab run tilt-stabilize --out out/tilt-stabilize
	$(VENV)/bin/rotorlab run smc-attitude --out out/smc-attitude

# two processes, each test file in one of them: with an empty compile cache most of the
# suite's time is numba compiling kernels, one core each, and two files compile different
# kernels side by side (measured on the project's 2-core machine with an empty cache:
# 12 min 17 s in one process, 6 min 9 s in two; warm, 5 min 10 s against 4 min 5 s)
test: $(VENV)/.installed-test chromium
	$(PY) -m pytest -n 2 --dist loadfile

# the documentation site into site/ (mkdocs.yml; the suite builds it too, in strict mode)
$(VENV)/.installed-docs: $(VENV)/.installed
	$(PY) -m pip install --quiet -e '.[docs]'
	touch $@

docs: $(VENV)/.installed-docs
	$(VENV)/bin/mkdocs build --strict

# the report's browser test (tests/test_report.py) needs Chromium: Debian's package,
# installed here when missing (as root: apt-get, about 2 minutes); nothing is done when it
# is present, and where it cannot be installed the test is skipped and says why
chromium:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    echo "installing Chromium from Debian's packages for the report's browser test ..."; \
	    { DEBIAN_FRONTEND=noninteractive apt-get update -q && \
	      DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; } >/dev/null \
	      || echo "could not install Chromium: the report's browser test will be skipped"; \
	  else \
	    echo "Chromium is missing and installing it needs root and apt-get: the report's" \
	         "browser test will be skipped"; \
	  fi; }

# the CLI fuzz test at 20,000 random examples (the suite runs the same 1,000 every time);
# ROTORLAB_FUZZ_LOG=FILE records each example's exit code and first stderr line
ROTORLAB_FUZZ_EXAMPLES ?= 20000
fuzz: $(VENV)/.installed-test
	ROTORLAB_FUZZ_EXAMPLES=$(ROTORLAB_FUZZ_EXAMPLES) $(PY) -m pytest -q -p no:cacheprovider tests/test_fuzz.py

results: $(VENV)/.installed
	$(PY) -m rotorlab.analysis.results --markdown
	$(PY) -m rotorlab.studies.tables

bench: $(VENV)/.installed
	$(VENV)/bin/rotorlab bench

clean:
	rm -rf out site .pytest_cache
