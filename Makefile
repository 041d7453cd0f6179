PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
DEVSTAMP := $(VENV)/.installed-dev

.PHONY: demo test bench clean warm

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e .
	touch $@

$(DEVSTAMP): $(BIN)/python pyproject.toml
	$(BIN)/pip install -q -e '.[dev]'
	touch $@ $(STAMP)

# Bytecode of the package's modules, as a regular (non-editable) pip install writes it: where
# PYTHONDONTWRITEBYTECODE is set, each process would otherwise compile the sources again
# (0.3-0.7 s of every command here).
BYTECODE := $(BIN)/python -m compileall -q src/fuzzloc

# The compiled engine is compiled once (about 35 s here, shared among the cores) into numba's cache; later runs load it.
# `python -m fuzzloc.engine.warm` compiles the engine of still groups and prints its time; `fuzzloc
# warm` then the tracking kernels (motion, shaving, outlier variants: one tiny track) and the passes
# around a fixed point (initial cuts, nesting, dense results: one tiny localize).
WARM := $(BIN)/python -m fuzzloc.engine.warm && $(BIN)/python -m fuzzloc warm
warm: $(STAMP)
	$(BYTECODE)
	$(WARM)

demo: $(STAMP)
	$(BYTECODE)
	$(WARM)
	$(BIN)/python -m fuzzloc.demo --out out

test: $(DEVSTAMP)
	$(BIN)/pip install -q 'gtsam>=4.2' || echo "gtsam not installable here: the campaign tests of its method are skipped"
	$(BYTECODE)
	$(WARM)
	$(BIN)/python -m pytest -n auto

bench: $(DEVSTAMP)
	$(BIN)/pip install -q 'gtsam>=4.2' || echo "gtsam not installable here: its comparison is skipped"
	$(BIN)/pip install -q 'codac>=2.1,<2.2' || echo "codac not installable here: its comparison is skipped"
	$(BYTECODE)
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) out build src/*.egg-info
