"""`aros-bench regress` (report/regress.py): a baseline written with --update, checked against a new run
row by row, and the rules that compare a row."""

import pandas as pd
import pytest
from support.cli import aros

from aros_bench.report.regress import compare, read_baseline, write_baseline
from aros_bench.store.reading import read_records


@pytest.fixture(scope="module")
def baseline(tmp_path_factory):
    """A real baseline from a tiny config, made with --update."""
    folder = tmp_path_factory.mktemp("regress")
    config = folder / "tiny.toml"
    config.write_text('problems = ["P1a", "P3b"]\ndts = [0.1]\nsolvers = ["ipopt", "uno-filtersqp"]\n')
    path = folder / "baseline.csv"
    args = ["--update", "--kernels", "native,other", "--baseline", path, "--config", config]
    result = aros("regress", *args, "--out", folder / "first")
    assert result.code == 0, result.output
    return folder, config, path


def run_regress(folder, config, path, name):
    return aros("regress", "--baseline", path, "--config", config, "--out", folder / name)


def test_unchanged_baseline_passes(baseline):
    folder, config, path = baseline
    result = run_regress(folder, config, path, "again")
    assert result.code == 0, result.output
    assert "4 rows match" in result.err


def test_update_ran_another_kernel_and_pinned_what_it_shown_stable(baseline):
    folder, _, path = baseline
    other = [d for d in (folder / "first").iterdir() if d.is_dir() and (d / "records.jsonl").is_file()]
    assert len(other) == 1
    kernels = {r["provenance"]["blas"] for r in read_records(other[0])}
    assert kernels <= {other[0].name, "Haswell"}  # Zen runs OpenBLAS's Haswell kernels
    frame = read_baseline(path)
    assert frame["pinned"].any()
    assert frame.loc[frame["pinned"], "why"].str.startswith("stable over start 0 under").all()


def test_objective_moved_by_one_percent_fails_naming_the_row(baseline):
    folder, config, path = baseline
    moved = folder / "moved.csv"
    frame = read_baseline(path)
    row = frame.index[frame["pinned"] & (frame["problem"] == "P3b")][0]
    label = f"P3b N_T=10 {frame.loc[row, 'solver']}"
    frame.loc[row, "objective"] *= 1.01
    write_baseline(frame, moved)
    result = run_regress(folder, config, moved, "moved")
    assert result.code == 1
    assert label in result.out
    assert "objective" in result.out
    assert "P1a" not in result.out


def frame(**overrides):
    row = {
        "problem": "P1a",
        "dt": None,
        "N_T": None,
        "solver": "ipopt",
        "status_class": "solved",
        "status": "optimal",
        "objective": 1.0,
        "M": 45,
        "solver_version": "1",
    }
    row.update(overrides)
    return pd.DataFrame([row])


@pytest.mark.parametrize(
    ("now", "fails"),
    [
        ({}, False),
        ({"objective": 1.0 + 5e-5}, False),  # within 1e-6 + 1e-4 |f|
        ({"objective": 1.0 + 2e-4}, True),
        ({"objective": 1.0 - 2e-4}, True),  # either direction
        ({"M": 46}, True),
        ({"status_class": "failed", "status": "iteration_limit", "objective": None}, True),
    ],
    ids=["same", "objective-within-tolerance", "objective-up", "objective-down", "M", "worse-class"],
)
def test_compare_rules(now, fails):
    result = compare(frame(), frame(**now))
    assert bool(result.failures) == fails


def test_better_class_is_an_improvement_and_versions_are_warnings():
    old = frame(status_class="feasible", status="feasible", objective=2.0)
    result = compare(old, frame(solver_version="2"))
    assert not result.failures
    assert result.improvements and "feasible → optimal" in result.improvements[0]
    assert any("version" in w for w in result.warnings)


def test_absent_row_is_a_warning():
    result = compare(frame(), frame(solver="snopt"))
    assert not result.failures
    assert any("not in this run" in w for w in result.warnings)
    assert any("new, not in the baseline" in w for w in result.warnings)


@pytest.mark.parametrize(
    ("old", "now", "fails", "warned"),
    [
        ({"engine": "c"}, {"engine": "c", "objective": 1.5}, True, False),  # same engine: compared
        ({"engine": "c"}, {"engine": "sx", "objective": 1.5}, False, True),  # another rounds otherwise
        ({}, {"engine": "sx", "objective": 1.5}, True, False),  # a baseline without engines: compared
        (
            {"engine": "c"},
            {"engine": "sx", "status_class": "failed", "status": "local_infeasibility", "objective": None},
            True,
            False,
        ),  # a worse class fails on any engine
    ],
    ids=["same-engine", "another-engine", "baseline-without-engine", "worse-class-another-engine"],
)
def test_objectives_are_compared_on_the_same_engine_only(old, now, fails, warned):
    result = compare(frame(**old), frame(**now))
    assert bool(result.failures) == fails
    assert any("another engine" in w for w in result.warnings) == warned


def test_regress_runs_in_parallel_with_the_same_verdict(baseline):
    """Issue 22, item 13: -j on regress; single-threaded solves give the same rows at -j 2."""
    folder, config, path = baseline
    result = aros("regress", "--baseline", path, "--config", config, "--out", folder / "j2", "-j", "2")
    assert result.code == 0, result.output
    assert "4 rows match" in result.err
    assert {r["jobs"] for r in read_records(folder / "j2")} == {2}
