"""What each plugin declares (issue 23 item 4) is what its docstring, `list solvers --format
markdown`, the tables' row order, the records' provenance and docs/harness.md §9 say, and its
status map as data gives the claims the code gave before it was data."""

from __future__ import annotations

import re
import sys

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO

from aros_bench.report import cells
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, Solver
from aros_bench.solvers.describe import option_table, shown, status_table
from aros_bench.store.records import provenance

NAMES = registry.names()
HARNESS_MD = REPO / "docs" / "harness.md"


@pytest.mark.parametrize("name", NAMES)
def test_the_docstring_renders_the_declared_options_and_status_map(name: str) -> None:
    plugin = registry.get(name)
    doc = sys.modules[type(plugin).__module__].__doc__ or ""
    assert option_table(plugin.options) in doc
    assert plugin.status_map is not None and status_table(plugin.status_map) in doc


def test_list_solvers_markdown_shows_every_plugins_facts() -> None:
    result = aros("list", "solvers", "--format", "markdown")
    assert result.code == 0 and result.err == "", result.err
    text = result.out
    assert text.startswith("| name | family | available | version | reason |\n| --- |")
    for name in NAMES:
        plugin = registry.get(name)
        section = text.split(f"## `{name}`\n", 1)[1].split("\n## ", 1)[0]
        assert f"table order {plugin.table_order}" in section
        assert f"paper's row {plugin.paper_row}" in section
        assert (option_table(plugin.options) or "Options: none.") in section
        assert plugin.status_map is not None and status_table(plugin.status_map) in section


def test_list_solvers_plain_is_unchanged() -> None:
    result = aros("list", "solvers")
    assert result.code == 0 and result.err == "", result.err
    lines = result.out.splitlines()
    assert lines[0].split() == ["name", "family", "available", "version", "reason"]
    assert [line.split()[0] for line in lines[1:]] == NAMES
    assert_one_line_exit_2(aros("list", "solvers", "--json", "--format", "markdown"), "choose one")


def test_list_problems_markdown_is_a_grid() -> None:
    result = aros("list", "problems", "--format", "markdown")
    assert result.code == 0 and result.err == "", result.err
    lines = result.out.splitlines()
    assert lines[0] == "| problem | part | scene | dt | n_vars | M |" and lines[1].startswith("| --- |")
    assert any(line.startswith("| P1a | a |") for line in lines[2:])


def test_table_order_and_provenance_come_from_the_plugins() -> None:
    assert (
        cells.SOLVER_ORDER
        == registry.table_order()
        == (
            "ipopt-lbfgs",
            "ipopt",
            "cyipopt",
            "snopt",
            "bonmin",
            "couenne",
            "uno-filtersqp",
            "nlopt-slsqp",
            "nlopt-auglag",
            "scipy-slsqp",
            "scipy-trust-constr",
            "scip",
            "scip-global",
            "gurobi",
        )
    )
    packages = tuple(provenance(registry.packages())["packages"])  # in the order records list them
    assert packages == (
        *("aros-bench", "pyomo", "casadi", "numpy", "scipy", "nlopt", "unopy", "pyscipopt"),
        *("drake", "cyipopt", "pyomo-ripopt", "gurobipy"),
    )


def _docs_rows() -> dict[str, list[str]]:
    """docs/harness.md §9's solver table: row name → its cells."""
    section = HARNESS_MD.read_text(encoding="utf-8").split("## 9. The solver rows", 1)[1].split("\n## ", 1)[0]
    rows = {}
    for line in section.splitlines():
        if line.startswith("| `"):
            cells_ = [cell.strip() for cell in line.strip("|").split(" | ")]
            rows[cells_[0].strip("`")] = cells_
    return rows


def test_the_docs_solver_rows_agree_with_the_declarations() -> None:
    """A row docs/harness.md §9 shows says what its plugin declares (a plugin need not have one)."""
    rows = _docs_rows()
    assert set(rows) >= {"ipopt", "scip"}, sorted(rows)
    for name, (_, family, paper_row, _, defaults, keys) in rows.items():
        if name not in NAMES:
            continue
        plugin = registry.get(name)
        assert (family, paper_row) == (plugin.family, plugin.paper_row), name
        same = re.fullmatch(r"as `([\w-]+)`", keys)
        if same:  # as another row: the same keys, which that row lists
            assert plugin.options.declared() == registry.get(same.group(1)).options.declared(), name
            keys = rows[same.group(1)][5]
        if plugin.options.any_key:
            assert keys == "any key", name
        else:
            listed = set() if keys == "—" else {key.strip() for key in keys.split(",")}
            assert listed == set(plugin.options.extra), name
        same = re.match(r"as `([\w-]+)`", defaults)
        if same:  # as another row: the same defaults, which that row lists
            assert plugin.options.defaults == registry.get(same.group(1)).options.defaults, name
            defaults = rows[same.group(1)][4]
        for key, value in plugin.options.defaults.items():
            assert f"{key} {shown(value)}".replace("-", "−") in defaults, (name, key)


@pytest.mark.parametrize(
    ("name", "status", "claim"),
    [
        ("ipopt", "Feasible_Point_Found", Claim.ACCEPTABLE),
        ("ipopt", "Restoration_Failed", Claim.FAILED),
        ("snopt", 13, Claim.INFEASIBLE),
        ("snopt", 17, Claim.FAILED),
        ("snopt", 33, Claim.ITERATION_LIMIT),
        ("snopt", "kIterationLimit", Claim.ITERATION_LIMIT),
        ("snopt", "kUnbounded", Claim.FAILED),
        ("bonmin", "MINLP_ERROR", Claim.FAILED),
        ("uno-filtersqp", "ITERATION_LIMIT/INFEASIBLE_SMALL_STEP", Claim.INFEASIBLE),
        ("uno-filtersqp", "SUCCESS/FEASIBLE_FJ_POINT", Claim.ACCEPTABLE),
        ("uno-filtersqp", "SUCCESS/NOT_OPTIMAL", Claim.FAILED),
        ("uno-filtersqp", "TIME_LIMIT/FEASIBLE_KKT_POINT", Claim.TIME_LIMIT),
        ("nlopt-slsqp", "XTOL_REACHED", Claim.CONVERGED),
        ("nlopt-slsqp", "code 7", Claim.FAILED),
        ("scipy-slsqp", 9, Claim.ITERATION_LIMIT),
        ("scipy-slsqp", 4, Claim.FAILED),
        ("scipy-trust-constr", 0, Claim.ITERATION_LIMIT),
        ("scip", "gaplimit", Claim.CONVERGED),
        ("scip", "sollimit", Claim.FAILED),
        ("couenne", 150, Claim.ACCEPTABLE),
        ("couenne", -1, Claim.FAILED),
    ],
    ids=lambda value: str(value),
)
def test_a_status_map_gives_the_claims_the_code_gave(name: str, status: object, claim: Claim) -> None:
    plugin: Solver = registry.get(name)
    assert plugin.status_map is not None
    assert plugin.status_map.claim(status) == claim
