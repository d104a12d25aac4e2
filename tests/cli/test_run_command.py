"""`aros-bench run` as a user types it: solver lists may be comma-separated, `--certify` shows the
certificate's margin and where it is, and a run that solved nothing says why and exits 1."""

from __future__ import annotations

import numpy as np
import pytest
from support.cli import aros

from aros_bench.store.reading import read_records


def test_solver_lists_may_be_comma_separated(tmp_path):
    """Issue 22, item 6: `--solver a,b` is `--solver a --solver b`."""
    out = tmp_path / "run"
    args = ["run", "--problem", "P1a", "--solver", "ipopt,uno-filtersqp", "--solver", "scipy-slsqp"]
    ran = aros(*args, "--json", "--out", out)
    assert ran.code == 0
    solvers = [line.split('"solver": "')[1].split('"')[0] for line in ran.out.splitlines()]
    assert solvers == ["ipopt", "uno-filtersqp", "scipy-slsqp"]


def test_run_certify_shows_the_certificates_margin_and_where(p1b_certified):
    """Item 8: `certified False` alone does not say by how much or where; the table shows the margin
    and its row (τ, sphere, object), and the record's certified_where is that row. The run is the
    session's `run --problem P1b --dt 0.1 --certify` (conftest.py)."""
    from aros_bench.models.catalog import resolve_instance, resolve_scene
    from aros_bench.models.margins import RowKey, row_values

    out, ran = p1b_certified
    header, *rows = [line for line in ran.out.splitlines() if line.strip()]
    assert header.split()[-2:] == ["certified_min_margin", "certified_where"]  # the last columns
    (record,) = read_records(out)
    where = record["certified_where"]
    shown = f"τ={where['tau']:.4g} sphere {where['sphere']} vs {where['object']}"
    assert rows[-1].endswith(shown)
    assert float(rows[-1].removesuffix(shown).split()[-1]) == pytest.approx(
        record["certified_min_margin"], rel=1e-5
    )
    scene, _ = resolve_scene("P1b", None, None)
    instance = resolve_instance(scene, "b", 0.1)
    key = RowKey(where["tau"], where["sphere"], where["object"])
    (value,) = row_values(instance, [key], np.array(record["x"]))
    if record["certified"]:  # the bound's row, at its interval's midpoint: at or above the bound
        assert value >= record["certified_min_margin"] - 1e-12
    else:  # the counterexample: the value found there
        assert value == pytest.approx(record["certified_min_margin"], abs=1e-9)


def test_nothing_solved_says_why_and_exits_1(tmp_path):
    ran = aros("run", "--problem", "P1a", "--solver", "couenne", "--out", tmp_path / "o")
    err = ran.err
    assert ran.code == 1
    assert "P1a couenne: not_installed:" in err and "nothing was solved" in err
