# Two entry points (README): `make reproduce` and `make test`. Each builds its venvs from scratch if needed.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# The CPU build of torch, installed before anything that asks for torch so that pip never resolves
# a multi-GB CUDA build; a requirement it satisfies installs nothing more.
TORCH  ?= torch==2.13.0
# The library versions CI tests: the compatibility table of docs/libraries.md (tests check the installed versions
# against it). RLlib and TorchRL each get their own venv: ray[rllib] pins gymnasium==1.2.2.
PINS         ?= gymnasium==1.4.0 pettingzoo==1.28.0 stable-baselines3==2.9.2 supersuit==3.11.0 ray==2.61.0 minari==0.5.4
RLLIB_PINS   ?= ray[rllib]==2.61.0 pettingzoo==1.28.0 stable-baselines3==2.9.2
TORCHRL_PINS ?= torchrl==0.14.1 tensordict==0.14.3 pettingzoo==1.28.0 gymnasium==1.4.0 minari[hdf5]==0.5.4
BROWSER_PINS ?= playwright==1.66.0
# the wheel's smoke test: what a user's fresh venv gets beside the wheel (and the CPU torch first)
WHEEL_PINS   ?= gymnasium==1.4.0 pettingzoo==1.28.0 stable-baselines3==2.9.2
PACKAGING    ?= build==1.6.1 twine
# the browser of the report's test: Debian's Chromium (installed by setup-browser under CI; Playwright's own
# browser downloads are not used)
CHROMIUM     ?= /usr/bin/chromium
RLLIB_VENV   ?= .venv-rllib
TORCHRL_VENV ?= .venv-torchrl
DOCS_VENV    ?= .venv-docs
RESULTS      := build/test-results
# the env tests that also run under the gymnasium version ray pins (the gymnasium>=1.0 floor promises it)
ENV_TESTS    := tests/test_envs.py tests/test_conditions.py tests/test_task.py tests/test_one_code_path.py tests/test_stages.py

quoted = $(foreach p,$(1),'$(p)')

.PHONY: setup setup-test kernels setup-rllib setup-torchrl setup-docs setup-browser reproduce test test-main test-rllib \
        test-torchrl test-browser test-wheel setup-wheel docs docs-serve notebooks bench clean main-suite other-venvs rllib-suite \
        the-rest

%/bin/python:
	$(PYTHON) -m venv $*
	$*/bin/python -m pip install -q --upgrade pip

# an editable install, then its kernels compiled once into marine_formation/_kernels (as the wheel's build ships
# them; skipped while they match the sources): every later process, in every venv of this clone, loads them
setup: $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[plot]'
	$(BIN)/python -m marine_formation.precompile

setup-test: $(BIN)/python
	$(BIN)/python -m pip install -q '$(TORCH)'
	$(BIN)/python -m pip install -q -e '.[test,plot]' $(call quoted,$(PINS))

# the clone's shipped kernels (a no-op while they match the sources); make test builds them beside the other venvs'
# installs, the suites load them
kernels:
	$(BIN)/python -m marine_formation.precompile

reproduce: setup
	$(BIN)/marine-formation reproduce --out results

# one worker per core, a test file per worker (its module fixtures built once); a cold run is mostly numba
# compiling the kernels' variants, which the workers share through the on-disk cache
RUN_MAIN    = $(BIN)/python -m pytest -q -n auto --dist loadfile --junitxml=$(RESULTS)/main.xml
RUN_RLLIB   = $(RLLIB_VENV)/bin/python -m pytest -q --junitxml=$(RESULTS)/rllib.xml tests/compat/test_rllib.py
RUN_RLLIB_ENVS = $(RLLIB_VENV)/bin/python -m pytest -q --junitxml=$(RESULTS)/rllib-envs.xml $(ENV_TESTS)
RUN_TORCHRL = $(TORCHRL_VENV)/bin/python -m pytest -q --junitxml=$(RESULTS)/torchrl.xml tests/compat/test_torchrl.py
RUN_BROWSER = CHROMIUM=$(CHROMIUM) $(BIN)/python -m pytest -q --junitxml=$(RESULTS)/browser.xml tests/browser
RUN_WHEEL   = TORCH='$(TORCH)' WHEEL_PINS='$(WHEEL_PINS)' $(BIN)/python -m pytest -q --junitxml=$(RESULTS)/wheel.xml \
              tests/wheel
# MkDocs and Material print notices of their successors on every run; these variables turn them off
MKDOCS      = NO_MKDOCS_2_WARNING=1 DISABLE_MKDOCS_2_WARNING=true $(DOCS_VENV)/bin/mkdocs
BUILD_DOCS  = $(MKDOCS) build --strict

# CI's command: the clone's kernels and the main suite while the other venvs install and the wheel is tested,
# then the RLlib integration tests beside the TorchRL suite, the strict docs build, the report page in Chromium
# and the env tests under RLlib's gymnasium (the kernels shipped into the clone serve every venv), and one
# closing line over the suites. Its critical path, measured: experiments/engine-log.md ("CI").
test: setup-test
	@mkdir -p $(RESULTS)
	$(MAKE) --no-print-directory -j2 --output-sync=target main-suite other-venvs
	$(MAKE) --no-print-directory -j2 --output-sync=target rllib-suite the-rest
	@$(PYTHON) .ci/summary.py $(RESULTS)/main.xml $(RESULTS)/rllib.xml $(RESULTS)/rllib-envs.xml \
	    $(RESULTS)/torchrl.xml $(RESULTS)/browser.xml $(RESULTS)/wheel.xml

# the suite's workers load the kernels shipped into the clone
main-suite: kernels
	$(RUN_MAIN)


# one after another: concurrent editable installs of the same tree would race on its egg-info (measured: the
# suites run beside the main suite instead of after it took 8 min 13 s in all against 6 min 55 s)
other-venvs:
	$(MAKE) --no-print-directory setup-rllib
	$(MAKE) --no-print-directory setup-torchrl
	$(MAKE) --no-print-directory setup-docs
	$(MAKE) --no-print-directory setup-browser
	$(MAKE) --no-print-directory setup-wheel
	$(RUN_WHEEL)

rllib-suite:
	$(RUN_RLLIB)

the-rest:
	$(RUN_TORCHRL)
	$(BUILD_DOCS)
	$(RUN_BROWSER)
	$(RUN_RLLIB_ENVS)

test-main: setup-test kernels
	@mkdir -p $(RESULTS)
	$(RUN_MAIN)

setup-rllib: $(RLLIB_VENV)/bin/python
	$(RLLIB_VENV)/bin/python -m pip install -q '$(TORCH)'
	$(RLLIB_VENV)/bin/python -m pip install -q -e '.[rllib,plot]' $(call quoted,$(RLLIB_PINS)) pytest pytest-xdist hypothesis

test-rllib: setup-rllib
	@mkdir -p $(RESULTS)
	$(RLLIB_VENV)/bin/python -m marine_formation.precompile
	$(RUN_RLLIB)
	$(RUN_RLLIB_ENVS)

setup-torchrl: $(TORCHRL_VENV)/bin/python
	$(TORCHRL_VENV)/bin/python -m pip install -q '$(TORCH)'
	$(TORCHRL_VENV)/bin/python -m pip install -q -e '.[torchrl,datasets]' $(call quoted,$(TORCHRL_PINS)) pytest

test-torchrl: setup-torchrl
	@mkdir -p $(RESULTS)
	$(TORCHRL_VENV)/bin/python -m marine_formation.precompile
	$(RUN_TORCHRL)

# Playwright in the main venv (not an editable reinstall: the main suite is running from it) and, under CI,
# Debian's Chromium; elsewhere a missing Chromium is reported and the browser test skips, saying why
setup-browser: $(BIN)/python
	$(BIN)/python -m pip install -q '$(BROWSER_PINS)'
	@if [ ! -x "$(CHROMIUM)" ]; then \
	  if [ "$$CI" = "true" ]; then apt-get update -qq && apt-get install -y -qq chromium >/dev/null; \
	  else echo "setup-browser: no $(CHROMIUM): the browser test will skip (Debian: apt-get install chromium)"; fi; fi

test-browser: setup-test kernels setup-browser
	@mkdir -p $(RESULTS)
	$(RUN_BROWSER)

# the distribution: sdist and wheel built, twine-checked, the wheel installed in a fresh venv outside the clone
setup-wheel: $(BIN)/python
	$(BIN)/python -m pip install -q $(PACKAGING)

test-wheel: setup-test kernels setup-wheel
	@mkdir -p $(RESULTS)
	$(RUN_WHEEL)

# the documentation site, built strictly (a warning, a broken link or an unresolved reference fails it)
setup-docs: $(DOCS_VENV)/bin/python
	$(DOCS_VENV)/bin/python -m pip install -q -e '.[docs]'

docs: setup-docs
	$(BUILD_DOCS)

docs-serve: docs
	$(MKDOCS) serve

# execute the notebooks in place (full budgets), so that the site renders their outputs
notebooks: setup-test
	$(BIN)/python notebooks/execute.py

bench: setup-test
	$(BIN)/python -m pip install -q -e '.[bench]'
	$(BIN)/marine-formation bench

clean:
	rm -rf $(VENV) $(RLLIB_VENV) $(TORCHRL_VENV) $(DOCS_VENV) results build site .pytest_cache
