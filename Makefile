# Two entry points (README): `make reproduce` and `make test`. Each builds .venv from scratch if needed.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
# The CPU build of torch, installed before the [test] extra so that pip never resolves
# a multi-GB CUDA build; a requirement it satisfies installs nothing more.
TORCH  ?= torch==2.13.0

.PHONY: setup setup-test reproduce test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

setup: $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[plot]'

setup-test: $(BIN)/python
	$(BIN)/python -m pip install -q '$(TORCH)'
	$(BIN)/python -m pip install -q -e '.[test,plot]'

reproduce: setup
	$(BIN)/marine-formation reproduce --out results

test: setup-test
	$(BIN)/python -m pytest -q

bench: setup-test
	$(BIN)/python -m pip install -q -e '.[bench]'
	$(BIN)/marine-formation bench

clean:
	rm -rf $(VENV) results .pytest_cache
