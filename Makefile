# Two targets do all the set-up on a fresh machine: `make run` (the main job) and `make test`.
# Each creates .venv and installs into it first; torch is pinned to the CPU build on this disk
# before the package, whose own metadata keeps a range.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
TORCH_PIN ?= torch==2.13.0
# Two test processes, each test file in one (so the Ray tests run one after another), but the
# golden plans' tests shared out one by one (tests/conftest.py).
PYTEST_ARGS ?= -n 2 --dist loadgroup

.PHONY: install run test clean

$(BIN)/.installed: pyproject.toml setup.cfg
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(TORCH_PIN)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $@

install: $(BIN)/.installed

run: install
	$(BIN)/dcte-run $(ARGS)

test: install
	$(BIN)/python -m pytest $(PYTEST_ARGS)

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .hypothesis
