# magstab -- two commands work on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
STAMP  := $(VENV)/.installed
TSTAMP := $(VENV)/.installed-test

.PHONY: demo test test-slow test-all test-visual sysdeps browser derive check bench clean help

help:
	@echo "make demo       create .venv, install magstab, run the main job"
	@echo "make test       create .venv, install with test extras, run the tests (fast set)"
	@echo "make test-slow  the slow tests (long simulations)"
	@echo "make test-visual screenshots of the real rerun viewer (native and web) and of HTML reports, checked"
	@echo "make sysdeps    Debian packages for headless pictures (mesa-vulkan-drivers, chromium); as root"
	@echo "                (demo and test install them when run as root; NO_SYSDEPS=1 skips that)"
	@echo "make browser    playwright-core (no browser download) into tests/visual/chromium_driver/node_modules"
	@echo "make bench      run benchmarks/ and write benchmarks/results.json"
	@echo "make derive     regenerate symbolic/derived/"

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PIP) install --quiet -e .
	@touch $@

$(TSTAMP): pyproject.toml | $(PY)
	$(PIP) install --quiet -e '.[test]'
	@touch $@ $(STAMP)

demo: $(STAMP) sysdeps
	$(VENV)/bin/magstab compile  # every shipped model, up front (cached: instant on the second run)
	$(VENV)/bin/magstab validate --quick --out out/validate --force

# PYTEST_ARGS: two pytest-xdist workers (in the test extra) by default, one per core of the 2-core
# machines this is measured on; a module's tests stay on one worker (--dist loadfile) so its compiled
# fixtures are built once; the workers share the compile cache (safe across processes).
# `make test PYTEST_ARGS=` runs serially.
PYTEST_ARGS ?= -n 2 --dist loadfile
test: $(TSTAMP) sysdeps
	$(PY) -m pytest -q $(PYTEST_ARGS)

test-slow: $(TSTAMP)
	$(PY) -m pytest -q -m slow $(PYTEST_ARGS)

test-all: $(TSTAMP)
	$(PY) -m pytest -q -m 'slow or not slow'

derive: $(STAMP)
	$(VENV)/bin/magstab derive

check: $(STAMP)
	$(VENV)/bin/magstab derive --check

bench: $(TSTAMP)
	$(PIP) install --quiet -e '.[test,bench]'
	$(PY) benchmarks/run.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache

# --- pictures: headless rerun viewer (Vulkan on Mesa's lavapipe) and headless Chromium -------------
# Idempotent and fast when everything is there (one dpkg-query per package, no apt-get at all).
# Not root, no apt-get, offline, or NO_SYSDEPS=1: say so and go on; the viewer pictures are then
# left out of reports (with the reason) and the visual tests skip (and fail under CI=true, where a
# skip would hide a missing install).  Before installing it says what and why.
SYSDEPS := mesa-vulkan-drivers chromium
NO_SYSDEPS ?=

sysdeps:
	@missing=""; \
	if command -v dpkg-query >/dev/null 2>&1; then \
	  for p in $(SYSDEPS); do \
	    dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	  done; \
	else echo "sysdeps: not a Debian system; install a Vulkan driver and Chromium yourself"; exit 0; fi; \
	if [ -z "$$missing" ]; then exit 0; fi; \
	why="mesa-vulkan-drivers: the rerun viewer draws headless on the CPU (pictures in reports); chromium: the web viewer and HTML report screenshots"; \
	if [ -n "$(NO_SYSDEPS)" ]; then \
	  echo "sysdeps: NO_SYSDEPS is set: not installing$$missing ($$why); reports go without viewer pictures"; exit 0; fi; \
	if [ "$$(id -u)" != 0 ]; then \
	  echo "sysdeps: not root, not installing$$missing ($$why); run 'sudo make sysdeps', or go on without them"; exit 0; fi; \
	echo "sysdeps: installing Debian packages$$missing with apt-get ($$why)."; \
	echo "sysdeps: to skip, stop now (Ctrl-C within 5 s) and run 'make demo NO_SYSDEPS=1'"; \
	if [ -z "$$CI" ] && [ -t 0 ]; then sleep 5; fi; \
	if (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing) \
	     >.sysdeps.log 2>&1; then rm -f .sysdeps.log; \
	else echo "sysdeps: apt-get failed (offline?), see .sysdeps.log; visual tests will skip"; fi

# playwright-core only (it ships no browser and downloads none); no lock file is written, so no
# download address is recorded in the repository.
BROWSER_DIR := tests/visual/chromium_driver
BROWSER_MOD := $(BROWSER_DIR)/node_modules/playwright-core/package.json

$(BROWSER_MOD): $(BROWSER_DIR)/package.json
	@if command -v npm >/dev/null 2>&1; then \
	  (cd $(BROWSER_DIR) && npm install --no-save --no-package-lock --no-audit --no-fund --loglevel=error) \
	    && touch $@ || echo "browser: npm install failed (offline?); web and HTML screenshot tests will skip"; \
	else echo "browser: npm not found; web and HTML screenshot tests will skip"; fi

browser: $(BROWSER_MOD)

test-visual: $(TSTAMP) sysdeps browser
	$(PY) -m pytest -q -m visual
