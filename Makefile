# swerve: every target sets itself up on a fresh machine.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python

.PHONY: venv test demo lint bench clean browser

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip setuptools wheel

# Every run reinstalls this checkout, editable, with every extra and the test tools. pip only
# checks what is already there, and --no-build-isolation skips a fresh build environment, so
# this is fast when nothing changed. --no-compile: a module is byte-compiled when first
# imported, and kept (PYTHONDONTWRITEBYTECODE is not passed on), not every installed file up
# front (about 20 s of a fresh install).
unexport PYTHONDONTWRITEBYTECODE
venv: | $(PY)
	$(PY) -m pip install -q --disable-pip-version-check --no-build-isolation --no-compile \
	  -e ".[all,test]"

lint: venv
	$(VENV)/bin/ruff check src tests

# Headless Chromium for the report test: installed from Debian when missing and running as root
# (as CI does); otherwise the browser test is skipped and says why.
browser:
	@if command -v chromium >/dev/null && command -v chromedriver >/dev/null; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	    chromium chromium-driver >/dev/null) || echo "chromium could not be installed"; \
	else echo "chromium missing and not root: the browser test will be skipped"; fi

# the suite runs on every core (pytest-xdist), its workers sharing the designs they make
# (tests/conftest.py); numba's kernels are compiled once first, by two processes between them
# (tests/compile_kernels.py), not by every worker at the same time
test: venv lint browser
	$(PY) tests/compile_kernels.py
	$(VENV)/bin/pytest -q -n auto

demo: venv
	$(VENV)/bin/swerve run paper-scenario-1 --out out/demo

bench: venv
	$(VENV)/bin/swerve bench sim

clean:
	rm -rf $(VENV) out .pytest_cache
