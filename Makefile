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

# The compiled engine is compiled once (about a minute here) into numba's cache; later runs load it.
# The tracking kernels (motion, shaving, outlier variants) are compiled by one tiny track, and the
# passes around a fixed point (initial cuts, nesting, dense results) by one tiny localize.
WARM_CALLS := import fuzzloc; fuzzloc.localize(fuzzloc.simulate(4, seed=1), levels=[0.2, 0.5]); fuzzloc.track(fuzzloc.simulate_motion(3, 4, 0.5, landmarks=2, seed=1, family='gfn'), levels=[0.1, 0.5], window=2, outliers=1)
warm: $(STAMP)
	$(BYTECODE)
	$(BIN)/python -m fuzzloc.engine.warm
	$(BIN)/python -c "$(WARM_CALLS)"

demo: $(STAMP)
	$(BYTECODE)
	$(BIN)/python -m fuzzloc.engine.warm
	$(BIN)/python -c "$(WARM_CALLS)"
	$(BIN)/python -m fuzzloc.demo --out out

test: $(DEVSTAMP)
	$(BIN)/pip install -q 'gtsam>=4.2' || echo "gtsam not installable here: the campaign tests of its method are skipped"
	$(BYTECODE)
	$(BIN)/python -m fuzzloc.engine.warm
	$(BIN)/python -c "$(WARM_CALLS)"
	$(BIN)/python -m pytest -n auto

bench: $(DEVSTAMP)
	$(BIN)/pip install -q 'gtsam>=4.2' || echo "gtsam not installable here: its comparison is skipped"
	$(BIN)/pip install -q 'codac>=2.1,<2.2' || echo "codac not installable here: its comparison is skipped"
	$(BYTECODE)
	$(BIN)/python -m bench

clean:
	rm -rf $(VENV) out build src/*.egg-info
