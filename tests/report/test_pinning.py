"""A baseline pins an objective only where every kernel and perturbed copy agrees (issue 21)."""

import pandas as pd
import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.errors import UserError
from aros_bench.report.pinning import pinned_baseline
from aros_bench.report.regress import compare, read_baseline, write_baseline


def record(objective=0.5, status="optimal", copy=None, solver="scipy-slsqp", **overrides):
    row = {
        "problem": "P3b",
        "dt": 0.05,
        "N_T": 20,
        "grid": "fixed",
        "solver": solver,
        "start": 0,
        "repeat": 0,
        "perturbation": copy,
        "status": status,
        "objective": objective,
        "M": 1199,
        "rows_to_solver": 1180,
        "n_vars": 22,
        "solver_version": "1.17.1",
        "engine": "c",
    }
    return row | overrides


def runs(native_objectives, other_objective, status="optimal"):
    """Start 0 and copies p1… under SkylakeX (the first objective is start 0), start 0 under Haswell."""
    native = [record(f, status, copy or None) for copy, f in enumerate(native_objectives)]
    return {"SkylakeX": native, "Haswell": [record(other_objective, status)]}


def test_a_row_every_observation_agrees_on_is_pinned():
    frame = pinned_baseline("SkylakeX", runs([0.5, 0.5 + 1e-9, 0.5], 0.5 - 1e-9))
    row = frame.iloc[0]
    assert bool(row["pinned"]) and row["objective"] == 0.5 and row["status_class"] == "solved"
    assert "SkylakeX, Haswell" in row["why"]


def test_another_kernels_optimum_unpins_and_says_where():
    frame = pinned_baseline("SkylakeX", runs([0.135628, 0.135628], 0.11196))
    row = frame.iloc[0]
    assert not row["pinned"]
    assert pd.isna(row["objective"])
    assert "0.135628 (SkylakeX, p1)" in row["why"] and "0.11196 (Haswell)" in row["why"]


def test_a_copy_of_another_class_keeps_both_classes():
    frame = pinned_baseline(
        "SkylakeX",
        {
            "SkylakeX": [record(1.0), record(14.2, "local_infeasibility", copy=1)],
            "Haswell": [record(1.0)],
        },
    )
    row = frame.iloc[0]
    assert not row["pinned"] and row["status_class"] == "solved|failed"
    assert "failed 14.2 (p1)" in row["why"]


def test_one_kernel_pins_nothing():
    frame = pinned_baseline("SkylakeX", {"SkylakeX": [record(0.5), record(0.5, copy=1)]})
    assert not frame.iloc[0]["pinned"]
    assert "only one kernel" in frame.iloc[0]["why"]


def test_exact_columns_must_agree_everywhere():
    with pytest.raises(UserError, match="M differs"):
        pinned_baseline("SkylakeX", {"SkylakeX": [record()], "Haswell": [record(M=1200)]})


@pytest.fixture
def written(tmp_path):
    """A pinned row and an unpinned one, written and read back as regress reads them."""
    runs_ = {
        "SkylakeX": [record(0.5, solver="ipopt"), record(0.135628), record(0.2, copy=1)],
        "Haswell": [record(0.5, solver="ipopt"), record(0.11196)],
    }
    path = tmp_path / "baseline.csv"
    write_baseline(pinned_baseline("SkylakeX", runs_), path)
    return read_baseline(path)


def now(**changes):
    rows = {"ipopt": record(0.5, solver="ipopt"), "scipy-slsqp": record(0.11196)}
    for solver, change in changes.items():
        rows[solver] = rows[solver] | change
    frame = pd.DataFrame(list(rows.values()))
    frame["status_class"] = ["solved" if s == "optimal" else "failed" for s in frame["status"]]
    return frame


def test_the_written_baseline_reads_back_pinned_and_not(written):
    assert written.set_index("solver")["pinned"].to_dict() == {"ipopt": True, "scipy-slsqp": False}
    assert not compare(written, now()).failures


def test_a_pinned_objective_that_moves_one_percent_fails(written):
    result = compare(written, now(ipopt={"objective": 0.505}), kernel="Haswell")
    assert [f["row"] for f in result.failures] == ["P3b N_T=20 ipopt [Haswell]"]


def test_an_unpinned_row_is_checked_on_its_classes_only(written):
    assert not compare(written, now(**{"scipy-slsqp": {"objective": 9.0}})).failures
    failed = now(**{"scipy-slsqp": {"status": "local_infeasibility", "objective": 3.0}})
    result = compare(written, failed)
    assert [f["row"] for f in result.failures] == ["P3b N_T=20 scipy-slsqp"]
    assert "any of solved" in result.failures[0]["why"]


def test_exact_columns_are_compared_on_every_row(written):
    result = compare(written, now(**{"scipy-slsqp": {"rows_to_solver": 1181}}))
    assert "rows_to_solver 1180 → 1181" in result.failures[0]["why"]


@pytest.mark.parametrize(
    ("pinned", "why", "classes", "complaint"),
    [
        ("maybe", "x", "solved", "pinned 'maybe'"),
        ("false", "", "solved", "without a why"),
        ("true", "", "solved|failed", "several classes"),
        ("false", "x", "solved|won", "status_class"),
    ],
)
def test_a_malformed_pin_is_named(tmp_path, pinned, why, classes, complaint):
    path = tmp_path / "bad.csv"
    row = record() | {"status_class": classes, "pinned": pinned, "why": why}
    pd.DataFrame([row]).to_csv(path, index=False)
    with pytest.raises(UserError, match=complaint):
        read_baseline(path)


def test_an_unknown_kernel_is_one_line(tmp_path):
    assert_one_line_exit_2(
        aros("regress", "--kernels", "Pentium4", "--out", tmp_path / "o"), "unknown kernel 'Pentium4'"
    )
    assert not (tmp_path / "o").exists()


def test_kernels_resolve_once_each_own_first(monkeypatch):
    from aros_bench.sweep import kernel_sweeps

    monkeypatch.setattr(kernel_sweeps, "native_kernel", lambda: "SkylakeX")
    monkeypatch.setattr(kernel_sweeps, "runnable_kernels", lambda: ("Haswell", "Zen", "Prescott", "SkylakeX"))
    chosen = kernel_sweeps.resolve_kernels(["Haswell", "all", "native"], print)
    assert chosen == ["SkylakeX", "Haswell", "Zen", "Prescott"]
