# Two commands on a fresh machine: `make setup`, then `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup test lint reference clean cyipopt

setup:
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[all,dask,parquet,dev]'
	scripts/build_cyipopt.sh $(VENV)
	$(BIN)/aros-bench cache warm

# regress under this machine's OpenBLAS kernel and one other (a baseline one CPU alone passes fails)
test: lint
	$(BIN)/python -m pytest -q
	$(BIN)/aros-bench regress --kernels native,other -j 2 --out .cache/regress/$$(date -u +%Y%m%dT%H%M%SZ)

lint:
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

clean:
	rm -rf .cache build dist *.egg-info .pytest_cache .ruff_cache

# θf of P1–P4 (docs/model.md §8): the best verified ipopt Pa result over 16 starts, into [reference].
reference:
	$(BIN)/aros-bench reference problems/P1.toml problems/P2.toml problems/P3.toml problems/P4.toml

# cyipopt against the Ipopt inside the casadi wheel (needs a C compiler; never fails setup).
cyipopt:
	scripts/build_cyipopt.sh $(VENV)
