# Two commands on a fresh machine: `make setup`, then `make test`.
PYTHON ?= python3.11
VENV := .venv
BIN := $(VENV)/bin

.PHONY: setup test regress lint docs results-pages reference clean cyipopt

setup:
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[all,global,dask,parquet,robots,dev,docs]'
	scripts/build_cyipopt.sh $(VENV)
	$(BIN)/aros-bench cache warm

# Lint, the docs site and regress side by side, each target's output printed as it ends: mypy
# takes one core for ~25 s with no cache (see lint), and regress's solves end far from their CPU
# limits, so their results do not depend on the load. regress runs under this machine's OpenBLAS
# kernel and one other (a baseline one CPU alone passes fails). Then the tests, alone, on three
# pytest-xdist workers (one more than this machine's two cores, for the time tests wait on
# processes and clocks), each test file on one worker (its module fixtures made once); a test
# marked `serial` runs with no other beside it (tests/support/serial.py).
TEST_WORKERS ?= 3
test:
	$(MAKE) --no-print-directory -j 3 --output-sync=target lint docs regress
	$(BIN)/python -m pytest -q -n $(TEST_WORKERS) --dist loadfile

regress:
	$(BIN)/aros-bench regress --kernels native,other -j 2 --out .cache/regress/$$(date -u +%Y%m%dT%H%M%SZ)

# mypy's incremental cache is kept outside the checkout, in the user's cache folder, so that a
# fresh clone re-checks only what differs from the last check here (with no cache mypy takes ~26 s
# of one core, with it ~0.5 s); mypy validates every entry against the source's hash. One mypy at
# a time uses it (flock, where there is one): checkouts here may run `make test` at once.
# `MYPY_CACHE=.mypy_cache` keeps it in the checkout; `rm -rf ~/.cache/aros-bench-mypy` drops it.
MYPY_CACHE ?= $${XDG_CACHE_HOME:-$${HOME:-.}/.cache}/aros-bench-mypy
MYPY := $(BIN)/mypy --cache-dir "$(MYPY_CACHE)"
lint:
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	mkdir -p "$(MYPY_CACHE)"
	if command -v flock >/dev/null; then flock "$(MYPY_CACHE)/.lock" $(MYPY); else $(MYPY); fi

# The docs as a site (mkdocs.yml), strict: a broken link or anchor fails (not with --quiet, under
# which mkdocs 1.6 counts no warnings). Into .cache/ (git-ignored).
docs:
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict --site-dir .cache/site

# Each committed run's page, generated from its records (results/<run>/README.md; no figures), and
# the tables of results/robots.md, each from the command it names (scripts/generated_blocks.py).
results-pages:
	for run in paper continuous robustness suite global global-suite panda panda-suite; do \
	  $(BIN)/aros-bench report results/$$run --no-figures --force --out results/$$run/README.md && \
	  rm -f results/$$run/README.html; \
	done
	$(BIN)/python scripts/generated_blocks.py results/robots.md

clean:
	rm -rf .cache build dist *.egg-info .pytest_cache .ruff_cache

# θf of P1–P4 (docs/model.md §8): the best verified ipopt Pa result over 16 starts, into [reference].
reference:
	$(BIN)/aros-bench reference problems/P1.toml problems/P2.toml problems/P3.toml problems/P4.toml

# cyipopt against the Ipopt inside the casadi wheel (needs a C compiler; never fails setup).
cyipopt:
	scripts/build_cyipopt.sh $(VENV)
