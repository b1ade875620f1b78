# Two commands on a fresh machine (Python 3.11 with pip and venv):
#   make demo   creates .venv, installs bfc, compiles every bundled spec, runs a short shaped rollout
#   make test   creates .venv if needed, runs ruff and the test suite
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
SPECS := $(wildcard specs/*/*.yaml)

.PHONY: setup demo test lint bench clean

$(BIN)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# CPU torch first: a plain `torch` requirement would pull a CUDA build of several GB.
	$(BIN)/python -m pip install --quiet torch==2.13.0
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $@

setup: $(BIN)/.installed

demo: setup
	@for spec in $(SPECS); do echo "== bfc compile $$spec"; $(BIN)/bfc compile $$spec || exit $$?; done
	$(BIN)/bfc inspect bounds robots/go1/go1.urdf --compare robots/go1/go1.xml
	$(BIN)/bfc rollout specs/cartpole/quadratic.yaml --steps 200
	$(BIN)/bfc rollout specs/walkers/halfcheetah-exp.yaml --steps 200

lint: setup
	$(BIN)/ruff check bfc tests benchmarks
	$(BIN)/ruff format --check bfc tests benchmarks

test: lint
	$(BIN)/python -m pytest -q

bench: setup
	$(BIN)/python benchmarks/overhead.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis
