"""Honest profiles (issue 13): performance profiles and the shifted geometric mean over (instance,
start) pairs, a colliding ° Pb counted as a failure (report/pairs.py, profiles.py, sgm.py), and
`aros-bench compare` (report/compare.py, cli/compare.py). Synthetic records, and
results/continuous read-only."""

from __future__ import annotations

import io
import itertools
import json
import math
import random
from pathlib import Path

import pandas as pd
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO
from support.records import record

from aros_bench.report import compare, pairs, profiles, sgm
from aros_bench.store.reading import read_records

CONTINUOUS = REPO / "results" / "continuous"
P1A = (("P1a", None, "fixed"), 0)
P1B = (("P1b", 0.1, "fixed"), 0)


def pb(**overrides) -> dict:
    return record(**{"time_limit_s": 60.0, **overrides})


def pa(**overrides) -> dict:
    return record(**{"part": "a", "time_limit_s": 60.0, **overrides})


def failed(**overrides) -> dict:
    base = {"status": "failed", "objective": None, "x": None, "collision_free": None}
    return pb(**{**base, **overrides})


# ----------------------------------------------------------------------------------------- profiles


def test_a_colliding_optimal_pb_is_a_failure():
    records = [
        pb(solver="ipopt", cpu_s=1.0, objective=0.5, collision_free=False),  # ° on its grid
        pb(solver="snopt", cpu_s=2.0, objective=0.7),
        pa(solver="ipopt", cpu_s=0.2, objective=1.0),
    ]
    times = profiles.performance_times(records)
    assert times["ipopt"] == {P1A: 0.2, P1B: math.inf}
    assert times["snopt"] == {P1B: 2.0}
    best, relative = profiles.relative_objectives(records)
    assert best == {P1A: 1.0, P1B: 0.7}  # the ° objective 0.5 is not the best known
    assert P1B not in relative["ipopt"] and relative["snopt"][P1B] == 1.0
    _, fractions = profiles.performance_profile(times)
    assert fractions["ipopt"][-1] == 0.5 and fractions["snopt"][-1] == 0.5
    caption = profiles.profile_caption(records)
    assert "(the tables' °) is a failure" in caption and "2 (instance, start) pairs" in caption
    assert "° runs count as solved" not in caption
    # the SGM charges it at its limit, as any failure
    table = sgm.sgm_table(records)
    ipopt = next(r for r in table.rows if r.solver == "ipopt")
    assert ipopt.solved == 1 and ipopt.pairs_run == 2


def test_adaptive_records_are_their_own_instance_and_must_be_collision_free():
    records = [
        pb(solver="ipopt", cpu_s=1.0),
        pb(solver="ipopt", cpu_s=3.0, grid="adaptive", certified=True, rounds=2),
        pb(solver="snopt", cpu_s=2.0, grid="adaptive", certified=True, rounds=2, collision_free=False),
    ]
    times = profiles.performance_times(records)
    adaptive = (("P1b", 0.1, "adaptive"), 0)
    assert times["ipopt"] == {P1B: 1.0, adaptive: 3.0}
    assert times["snopt"] == {adaptive: math.inf}
    assert "1 adaptive" in pairs.pairs_summary(records)


def test_perturbed_copies_are_left_out():
    records = [pb(solver="ipopt", cpu_s=1.0), pb(solver="snopt", cpu_s=2.0)]
    copies = [
        pb(solver=s, cpu_s=0.01, perturbation=k, status="failed") for s in ("ipopt", "snopt") for k in (1, 2)
    ]
    assert profiles.performance_times(records + copies) == profiles.performance_times(records)
    assert profiles.all_pairs(records + copies) == [P1B]
    assert sgm.csv(records + copies) == sgm.csv(records)
    assert "perturbed copies of start 0 left out (4 records)" in profiles.profile_caption(records + copies)


def test_every_instance_start_pair_is_counted():
    records = []
    for problem in ("P1", "P2"):
        for start in range(3):
            records.append(pa(scene=problem, solver="ipopt", start=start, cpu_s=1.0 + start))
            for dt in (0.1, 0.05):
                records.append(pb(scene=problem, dt=dt, solver="ipopt", start=start, cpu_s=2.0))
            records.append(pb(scene=problem, solver="ipopt", start=start, grid="adaptive", cpu_s=4.0))
    # snopt ran on P1a at start 0 only, and failed there; nobody solves P2b Δ=0.05 at start 2
    records.append(pa(scene="P1", solver="snopt", status="failed", objective=None, x=None))
    records = [r for r in records if not (r["problem"] == "P2b" and r["dt"] == 0.05 and r["start"] == 2)]
    records.append(failed(scene="P2", dt=0.05, solver="ipopt", start=2))
    expected = {
        ((f"P{k}{part}", dt, grid), start)
        for k in (1, 2)
        for start in range(3)
        for part, dt, grid in (
            ("a", None, "fixed"),
            ("b", 0.1, "fixed"),
            ("b", 0.05, "fixed"),
            ("b", 0.1, "adaptive"),
        )
    }
    found = profiles.all_pairs(records)
    assert set(found) == expected and len(found) == 24
    assert found[0] == P1A and found[-1] == (("P2b", 0.1, "adaptive"), 2)  # Pa first, adaptive last
    times = profiles.performance_times(records)
    _, fractions = profiles.performance_profile(times)
    assert fractions["ipopt"][-1] == pytest.approx(23 / 24) and fractions["snopt"][-1] == 0.0
    summary = pairs.pairs_summary(records)
    assert summary.startswith("24 (instance, start) pairs — 8 instances") and "starts 0–2" in summary
    assert "6 on fixed grids, 2 adaptive" in summary


def test_profile_figures_draw(tmp_path):
    records = [pb(solver=s, cpu_s=c, objective=f) for s, c, f in (("ipopt", 1.0, 1.0), ("snopt", 0.5, 1.5))]
    records += [pa(solver="ipopt", start=1, cpu_s=0.1), pb(solver="uno-filtersqp", collision_free=False)]
    for paths in (
        profiles.profile_figure(records, tmp_path / "profile"),
        profiles.objective_figure(records, tmp_path / "objective"),
    ):
        assert all(p.is_file() and p.stat().st_size > 1000 for p in paths)


def test_results_continuous_profiles_are_honest():
    records = read_records(CONTINUOUS)
    times = profiles.performance_times(records)
    colliding = [r for r in records if r["status"] == "optimal" and r["collision_free"] is not True]
    assert colliding  # the run has ° cells (every solver's Δ = 0.1 fixed grid)
    for r in colliding:
        pair = ((r["problem"], r["dt"], r.get("grid") or "fixed"), r["start"])
        assert times[r["solver"]][pair] == math.inf
    # 4 problems × (3 fixed Δ + adaptive), start 0
    assert len(profiles.all_pairs(records)) == 16
    assert "16 (instance, start) pairs — 16 instances" in profiles.profile_caption(records)


# ---------------------------------------------------------------------------------------------- SGM


def test_failures_are_charged_at_their_time_limit():
    records = [
        pb(solver="ipopt", cpu_s=1.0),
        failed(solver="ipopt", dt=0.05, cpu_s=0.3, time_limit_s=8.0),
    ]
    row = sgm.sgm_table(records).rows[0]
    assert row.sgm_s == pytest.approx(math.sqrt((1.0 + 0.1) * (8.0 + 0.1)) - 0.1)
    assert (row.solved, row.solved_common, row.common, row.charged_at_fallback) == (1, 1, 2, 0)


def test_a_solver_with_a_shorter_limit_does_not_gain_by_failing_fast():
    records = [
        pb(solver="ipopt", cpu_s=2.0, time_limit_s=60.0),
        failed(solver="scip", cpu_s=1.0, time_limit_s=1.0),
    ]
    rows = {row.solver: row for row in sgm.sgm_table(records).rows}
    assert rows["scip"].sgm_s == pytest.approx(60.0) and rows["ipopt"].sgm_s == pytest.approx(2.0)


def test_a_record_without_time_limit_is_charged_at_the_runs_largest_and_said_so():
    records = [
        pb(solver="ipopt", cpu_s=1.0, time_limit_s=30.0),
        failed(solver="ipopt", dt=0.05, time_limit_s=None),
    ]
    table = sgm.sgm_table(records)
    assert table.rows[0].sgm_s == pytest.approx(math.sqrt(1.1 * 30.1) - 0.1)
    assert "1 failure of the common set had no time_limit_s" in sgm.caption(records, table)
    assert "30 s, the largest time_limit_s of the run" in sgm.caption(records, table)
    old = [{**r, "time_limit_s": None} for r in records]  # records before schema 5
    table = sgm.sgm_table(old)
    assert table.rows[0].sgm_s == pytest.approx(math.sqrt(1.1 * 60.1) - 0.1)
    assert "60 s, the harness's default limit" in sgm.caption(old, table)


def test_the_common_set_leaves_out_pairs_where_a_solver_is_absent():
    records = [
        pb(solver="ipopt", dt=0.1, cpu_s=1.0),
        pb(solver="snopt", dt=0.1, cpu_s=4.0),
        pb(solver="ipopt", dt=0.05, cpu_s=1.0),
        pb(solver="snopt", dt=0.05, status="not_installed", objective=None, x=None, cpu_s=None),
        pb(solver="ipopt", dt=0.025, cpu_s=1.0),  # snopt has no record of it
        pb(solver="couenne", status="not_installed", objective=None, x=None, cpu_s=None),
    ]
    table = sgm.sgm_table(records)
    assert table.common == [P1B] and table.left_out == ["couenne"]
    rows = {r.solver: r for r in table.rows}
    assert rows["ipopt"].sgm_s == pytest.approx(1.0) and rows["snopt"].sgm_s == pytest.approx(4.0)
    assert rows["snopt"].relative == pytest.approx(4.0)  # SGM / lowest SGM
    assert (rows["ipopt"].solved, rows["ipopt"].pairs_run, rows["ipopt"].common) == (3, 3, 1)
    assert (rows["snopt"].pairs_run, rows["couenne"].sgm_s, rows["couenne"].compared) == (1, None, False)
    caption = sgm.caption(records, table)
    assert "Not compared (absent on every pair): couenne" in caption and "1 of the 3" in caption


def synthetic_run(seed: int) -> list[dict]:
    """Three solvers, Pa and Pb (two Δ, adaptive), two starts, up to three repeats, every status."""
    rng = random.Random(seed)
    statuses = ["optimal"] * 5 + ["feasible", "time_limit", "local_infeasibility", "not_installed", "failed"]
    grids = (("a", None, "fixed"), ("b", 0.1, "fixed"), ("b", 0.05, "fixed"), ("b", 0.1, "adaptive"))
    records = []
    for solver, scene, (part, dt, grid) in itertools.product(
        ("ipopt", "snopt", "scipy-slsqp"), ("P1", "P2"), grids
    ):
        where = {"scene": scene, "part": part, "dt": dt, "grid": grid, "solver": solver}
        for start in range(2):
            for repeat in range(rng.randint(1, 3)):
                status = rng.choice(statuses)
                numbers = status in ("optimal", "feasible")
                drawn = {
                    "status": status,
                    "objective": rng.uniform(0.1, 2.0) if numbers else None,
                    "x": [0.0] * 11 if numbers else None,
                    "cpu_s": None if status == "not_installed" else rng.uniform(0.01, 20.0),
                    "collision_free": (rng.random() < 0.7) if part == "b" else None,
                    "time_limit_s": rng.choice([None, 8.0, 30.0, 60.0]),
                }
                records.append(record(**where, start=start, repeat=repeat, **drawn))
        if part == "b":  # a perturbed copy, solved fast: it must change nothing
            records.append(record(**where, perturbation=1, cpu_s=1e-3))
    return records


def sgm_by_hand(records: list[dict], shift: float) -> dict[str, float | None]:
    """The SGM straight from the raw records, with plain loops: a second path."""
    groups: dict[tuple, list[dict]] = {}
    for r in records:
        if r["perturbation"] is not None:
            continue
        dt = r["dt"] if r["part"] == "b" else None
        key = (r["solver"], r["problem"], dt, r["grid"], r["start"])
        groups.setdefault(key, []).append(r)
    limits = [r.get("time_limit_s") for r in records if r.get("time_limit_s") is not None]
    fallback = max(limits) if limits else 60.0

    def solved(r: dict) -> bool:
        ok = r["status"] == "optimal" and r["objective"] is not None and r["x"] is not None
        return ok and (r["part"] == "a" or r["collision_free"] is True)

    absent_status = ("not_installed", "skipped")
    solvers = sorted({k[0] for k in groups})
    pair_keys = sorted({k[1:] for k in groups}, key=str)
    present = {s for (s, *_), rs in groups.items() if not all(r["status"] in absent_status for r in rs)}
    common = [
        p
        for p in pair_keys
        if all(
            (s, *p) in groups and not all(r["status"] in absent_status for r in groups[(s, *p)])
            for s in present
        )
    ]
    result: dict[str, float | None] = {}
    for s in solvers:
        if s not in present or not common:
            result[s] = None
            continue
        total = 0.0
        for p in common:
            reps = groups[(s, *p)]
            cpus = sorted(r["cpu_s"] for r in reps if r["cpu_s"] is not None)
            if any(solved(r) for r in reps) and cpus:
                n = len(cpus)
                t = cpus[n // 2] if n % 2 else (cpus[n // 2 - 1] + cpus[n // 2]) / 2
            else:  # the pair's limit: the largest any compared solver ran it under
                everyone = [r for o in present for r in groups.get((o, *p), [])]
                known = [r.get("time_limit_s") for r in everyone if r.get("time_limit_s") is not None]
                t = max(known) if known else fallback
            total += math.log(t + shift)
        result[s] = math.exp(total / len(common)) - shift
    return result


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize("shift", [sgm.SHIFT_S, 1.0])
def test_the_sgm_agrees_with_a_second_path(seed, shift):
    records = synthetic_run(seed)
    table = sgm.sgm_table(records, shift)
    expected = sgm_by_hand(records, shift)
    assert {r.solver for r in table.rows} == set(expected)
    for row in table.rows:
        if expected[row.solver] is None:
            assert row.sgm_s is None
        else:
            assert row.sgm_s == pytest.approx(expected[row.solver], rel=1e-12)


def test_sgm_renders_in_three_formats():
    records = synthetic_run(0)
    text = sgm.render(records, "markdown")
    assert "| Solver" in text and "SGM CPU (s)" in text and f"s = {sgm.SHIFT_S:g} s" in text
    frame = pd.read_csv(io.StringIO(sgm.render(records, "csv")))
    assert list(frame.columns) == list(sgm.CSV_COLUMNS) and len(frame) == 3
    latex = sgm.render(records, "latex")
    assert r"\begin{tabular}" in latex and r"\toprule" in latex and "_s" not in latex.replace(r"\_s", "")
    with pytest.raises(ValueError, match="unknown table format"):
        sgm.render(records, "html")
    with pytest.raises(ValueError, match="positive"):
        sgm.shifted_geometric_mean([1.0], 0.0)


# ------------------------------------------------------------------------------------------ compare


def write_run(folder: Path, records: list[dict]) -> Path:
    folder.mkdir(parents=True)
    (folder / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    return folder


@pytest.fixture
def two_runs(tmp_path):
    a = [
        pb(solver="ipopt", objective=1.0, cpu_s=1.0),
        pb(solver="ipopt", objective=1.0, cpu_s=3.0, repeat=1),  # median 2.0
        pb(solver="snopt", objective=2.0, cpu_s=2.0),
        pa(solver="scipy-slsqp", objective=5.0, cpu_s=0.5),
        pb(solver="uno-filtersqp", dt=0.05, cpu_s=1.0),
        pb(solver="snopt", perturbation=1, status="failed", objective=None, x=None),  # ignored
    ]
    b = [
        failed(solver="ipopt", cpu_s=6.0),  # solved → failed
        pb(solver="snopt", objective=2.5, cpu_s=1.0),  # objective moved, 2× faster
        pa(solver="scipy-slsqp", objective=5.0 + 1e-4, cpu_s=0.5),  # within 1e-6 + 1e-4·5
        pb(solver="bonmin", cpu_s=1.0),  # only in B
    ]
    return write_run(tmp_path / "A", a), write_run(tmp_path / "B", b)


def test_compare_reports_class_objective_and_cpu_ratio(two_runs):
    a, b = (read_records(folder) for folder in two_runs)
    rows = {(r.problem, r.dt, r.solver): r for r in compare.compare_runs(a, b)}
    ipopt = rows[("P1b", 0.1, "ipopt")]
    assert (ipopt.class_a, ipopt.class_b, ipopt.class_changed) == ("solved", "failed", True)
    assert ipopt.cpu_ratio == pytest.approx(3.0) and ipopt.objective_b is None and not ipopt.objective_moved
    snopt = rows[("P1b", 0.1, "snopt")]
    assert snopt.objective_moved and snopt.objective_diff == pytest.approx(0.5) and not snopt.class_changed
    assert snopt.cpu_ratio == pytest.approx(0.5)
    slsqp = rows[("P1a", None, "scipy-slsqp")]
    assert not slsqp.objective_moved and slsqp.cpu_ratio == pytest.approx(1.0)
    assert rows[("P1b", 0.1, "bonmin")].only_in == "B" and rows[("P1b", 0.05, "uno-filtersqp")].only_in == "A"
    order = [(r.problem, r.solver) for r in compare.compare_runs(a, b)]
    assert order[0] == ("P1a", "scipy-slsqp")  # Pa first, then the tables' solver order
    assert [s for p, s in order if p == "P1b"][:3] == ["ipopt", "snopt", "bonmin"]
    assert compare.summary(list(rows.values())) == (
        "3 cells compared: 1 changed class, 0 changed mark, 1 objective moved, median CPU ratio 1.00; "
        "1 only in A, 1 only in B"
    )


def test_compare_sees_a_pb_start_to_collide():
    a = [pb(solver="ipopt", objective=1.0, collision_free=True)]
    b = [pb(solver="ipopt", objective=1.0, collision_free=False)]
    (row,) = compare.compare_runs(a, b)
    assert (row.class_a, row.class_b, row.mark_a, row.mark_b) == ("solved", "solved", "", "°")
    assert row.mark_changed and row.changes() == "mark"
    assert "1 changed mark" in compare.summary([row])


def test_compare_command(two_runs):
    a, b = two_runs
    shown = aros("compare", a, b, "--json")
    assert shown.code == 0
    lines = [json.loads(line) for line in shown.out.splitlines()]
    assert len(lines) == 5 and {tuple(line) for line in lines} == {compare.CSV_COLUMNS}
    assert shown.err.count("\n") == 1 and shown.err.startswith("3 cells compared: 1 changed class")
    shown = aros("compare", a, b)
    assert shown.code == 0
    assert "| solved (optimal)" in shown.out and "failed† (failed)" in shown.out and "only in B" in shown.out
    shown = aros("compare", a, b, "--format", "csv")
    assert shown.code == 0
    frame = pd.read_csv(io.StringIO(shown.out))
    assert list(frame.columns) == list(compare.CSV_COLUMNS) and len(frame) == 5
    shown = aros("compare", a, b, "--format", "latex")
    assert shown.code == 0 and r"\begin{tabular}" in shown.out


def test_compare_run_with_itself_changes_nothing():
    shown = aros("compare", CONTINUOUS, CONTINUOUS, "--json")
    assert shown.code == 0
    rows = [json.loads(line) for line in shown.out.splitlines()]
    assert len(rows) == 192 and not any(
        r["class_changed"] or r["objective_moved"] or r["only_in"] for r in rows
    )
    assert (
        shown.err
        == "192 cells compared: 0 changed class, 0 changed mark, 0 objectives moved, median CPU ratio 1.00\n"
    )


@pytest.mark.parametrize("which", ["missing", "empty", "format"])
def test_compare_bad_input_is_one_line_and_exit_2(two_runs, tmp_path, which):
    a, b = two_runs
    (tmp_path / "empty").mkdir()
    args = {
        "missing": [a, tmp_path / "missing"],
        "empty": [tmp_path / "empty", b],
        "format": [a, b, "--format", "html"],
    }[which]
    refused = aros("compare", *args)
    assert_one_line_exit_2(refused)
    assert refused.out == ""
