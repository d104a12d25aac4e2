"""Verdict statistics (report/stats.py, Table 4) recomputed from raw records by a second path, the
perturbed starts, `run`'s multi-start summary, and the bad input of issue 13."""

from __future__ import annotations

import io
import json
import math
import random
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from test_tables import record

from aros_bench.cli.app import main
from aros_bench.harness.config import load_config
from aros_bench.harness.prepare import PERTURBATION_RAD, job_start, prepare, start_points
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.report.stats import COLUMNS, stats_rows, wilson_interval
from aros_bench.report.table4 import coin_flips
from aros_bench.store.reading import read_records

STATUSES = ["optimal", "optimal", "optimal", "local_infeasibility", "iteration_limit", "feasible", "error"]
CLASS = {"optimal": "solved", "feasible": "feasible", "not_installed": "absent", "skipped": "absent"}
TOL = (1e-6, 1e-6)


def synthetic_run(seed: int) -> list[dict]:
    """Random records of two instances × three solvers: K = 8 starts (some with two repeats) and
    P = 8 perturbed copies of start 0, statuses, objectives (some equal to within the tolerance),
    collisions and CPU drawn at random."""
    rng = random.Random(seed)
    records = []
    for problem, part, dt in (("P1a", "a", None), ("P2b", "b", 0.05)):
        for solver in ("ipopt", "snopt", "uno-filtersqp"):
            base = rng.choice([1.0, 2.5, 7.0])
            for start, copy in [(s, None) for s in range(8)] + [(0, c) for c in range(1, 9)]:
                objective = base + rng.choice([0.0, 0.0, 3e-7, 0.5, 2.0])
                for repeat in range(rng.choice([1, 1, 2])):
                    status = rng.choice(STATUSES)  # a repeat may end otherwise: the best kind is shown
                    records.append(
                        record(
                            problem=problem,
                            part=part,
                            scene=problem[:2],
                            dt=dt,
                            solver=solver,
                            start=start,
                            perturbation=copy,
                            repeat=repeat,
                            status=status,
                            objective=objective,
                            collision_free=None if part == "a" else rng.random() < 0.7,
                            cpu_s=rng.uniform(0.01, 2.0),
                        )
                    )
    return records


def wilson_by_roots(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson interval as the two p with |k/n − p| = z·sqrt(p(1−p)/n): a quadratic in p."""
    share = k / n
    a, b, c = 1 + z * z / n, -(2 * share + z * z / n), share * share
    roots = np.sort(np.roots([a, b, c]).real)
    return float(roots[0]), float(roots[-1])


def kind(r: dict) -> int:
    """The tables' cell kind, best first: optimal (Pb: collision-free), optimal colliding, feasible,
    local infeasibility, other failures (no absent status is drawn here)."""
    if r["status"] == "optimal":
        return 0 if r["part"] == "a" or r["collision_free"] is True else 1
    return {"feasible": 2, "local_infeasibility": 3}.get(r["status"], 4)


def second_path(records: list[dict]) -> dict[tuple, dict]:
    """Every statistic again, with plain loops over the raw records."""
    found: dict[tuple, dict] = {}
    keys = {(r["problem"], r["dt"], r["solver"]) for r in records}
    for problem, dt, solver in keys:
        mine = [r for r in records if (r["problem"], r["dt"], r["solver"]) == (problem, dt, solver)]

        def first(start, copy, mine=mine):
            group = [r for r in mine if r["start"] == start and r["perturbation"] == copy]
            return sorted(group, key=lambda r: (kind(r), r["repeat"]))[0], [r["cpu_s"] for r in group]

        def ok(r):
            return r["status"] == "optimal" and (r["part"] == "a" or r["collision_free"] is True)

        starts = sorted({r["start"] for r in mine if r["perturbation"] is None})
        wins = [s for s in starts if ok(first(s, None)[0])]
        everyone = [
            r
            for r in records
            if (r["problem"], r["dt"]) == (problem, dt) and r["perturbation"] is None and ok(r)
        ]
        best = min(r["objective"] for r in everyone) if everyone else None
        at_best = sum(first(s, None)[0]["objective"] - best <= TOL[0] + TOL[1] * abs(best) for s in wins)
        cpus = sorted(float(np.median(first(s, None)[1])) for s in wins)
        zero = first(0, None)[0]
        agree = 0
        copies = sorted({r["perturbation"] for r in mine if r["perturbation"] is not None})
        for copy in copies:
            other = first(0, copy)[0]
            same_class = CLASS.get(other["status"], "failed") == CLASS.get(zero["status"], "failed")
            close = abs(other["objective"] - zero["objective"]) <= TOL[0] + TOL[1] * abs(zero["objective"])
            agree += same_class and close
        found[(problem, dt, solver)] = {
            "successes": len(wins),
            "interval": wilson_by_roots(len(wins), len(starts)),
            "at_best": at_best,
            "median": cpus[len(cpus) // 2] if len(cpus) % 2 else sum(cpus[len(cpus) // 2 - 1 :][:2]) / 2,
            "iqr": float(pd.Series(cpus).quantile(0.75) - pd.Series(cpus).quantile(0.25)) if cpus else None,
            "stability": agree / len(copies),
        }
    return found


@pytest.mark.parametrize("seed", range(6))
def test_every_statistic_agrees_with_a_second_path(seed):
    records = synthetic_run(seed)
    frame = stats_rows(records)
    expected = second_path(records)
    assert len(frame) == len(expected) == 6
    for _, row in frame.iterrows():
        dt = None if pd.isna(row["dt"]) else row["dt"]
        want = expected[(row["problem"], dt, row["solver"])]
        assert row["starts"] == 8 and row["perturbed"] == 8
        assert row["successes"] == want["successes"]
        assert row["success_rate"] == pytest.approx(want["successes"] / 8)
        assert (row["success_low"], row["success_high"]) == pytest.approx(want["interval"], abs=1e-9)
        assert row["at_best"] == want["at_best"]
        assert row["stability"] == pytest.approx(want["stability"])
        assert row["verdict"] == ("stable" if want["stability"] >= 7 / 8 else "coin-flip")
        if want["successes"]:
            assert row["cpu_median_s"] == pytest.approx(want["median"])
            assert row["cpu_iqr_s"] == pytest.approx(want["iqr"])
        else:
            assert pd.isna(row["cpu_median_s"])


def test_wilson_interval_properties():
    for n in (1, 2, 8, 50):
        for k in range(n + 1):
            low, high = wilson_interval(k, n)
            assert 0.0 <= low <= k / n <= high <= 1.0
            assert (low == 0.0) == (k == 0) and (high == 1.0) == (k == n)
    assert wilson_interval(4, 8) == pytest.approx((0.2152, 0.7848), abs=1e-4)  # Wilson (1927), by hand


def test_a_colliding_pb_start_is_no_success_and_absent_cells_have_no_rates():
    records = [
        record(start=0, status="optimal", objective=1.0, collision_free=False),
        record(start=1, status="optimal", objective=1.5, collision_free=True),
        record(solver="couenne", start=0, status="not_installed", objective=None, x=None),
    ]
    frame = stats_rows(records).set_index("solver")
    assert frame.loc["ipopt", "successes"] == 1 and frame.loc["ipopt", "best_objective"] == 1.5
    assert frame.loc["ipopt", "at_best"] == 1 and frame.loc["ipopt", "own_best_start"] == 1
    assert (
        pd.isna(frame.loc["couenne", "successes"])
        and frame.loc["couenne", "start0_status"] == "not_installed"
    )
    assert pd.isna(frame.loc["ipopt", "stability"])  # no perturbed copies, no verdict


def test_perturbed_starts_are_small_seeded_and_inside_the_bounds():
    prepared = prepare(resolve_instance(resolve_scene("P1b", None, None)[0], "b", 0.1, None))
    x0 = start_points(prepared, 1)[0]
    nlp = prepared.nlp
    copies = [job_start(prepared, 0, copy) for copy in (1, 2, 1)]
    for x in copies:
        assert np.all(np.abs(x - x0) <= PERTURBATION_RAD) and np.any(x != x0)
        assert np.all(x >= nlp.lbx) and np.all(x <= nlp.ubx)
    assert np.array_equal(copies[0], copies[2]) and not np.array_equal(copies[0], copies[1])
    noise = np.random.default_rng(2).uniform(-PERTURBATION_RAD, PERTURBATION_RAD, nlp.n)
    assert np.array_equal(copies[1], np.clip(x0 + noise, nlp.lbx, nlp.ubx))


def test_run_prints_a_summary_and_resume_adds_only_new_copies(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", "--problem", "P1a", "--solver", "ipopt", "--starts", "3", "--perturbed", "2"]
    assert main([*args, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "success" in printed and "2/2 stable" in printed and printed.count("ipopt") == 1
    records = read_records(out)
    assert sorted((r["start"], r["perturbation"] or 0) for r in records) == [
        (0, 0),
        (0, 1),
        (0, 2),
        (1, 0),
        (2, 0),
    ]
    assert all(r["time_limit_s"] == 60.0 for r in records)
    assert main([*args, "--out", str(tmp_path / "all"), "--all-records"]) == 0
    assert capsys.readouterr().out.count("ipopt") == 5
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\nstarts = 1\nperturbed = 3\n')
    assert main(["bench", "--config", str(config), "--out", str(out), "--resume"]) == 0
    again = read_records(out)
    assert len(again) == 6 and {r["perturbation"] for r in again[5:]} == {3}
    assert main(["table", str(out), "--table", "stats", "--format", "csv"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert list(table.columns) == list(COLUMNS)
    assert {
        "problem",
        "dt",
        "grid",
        "solver",
        "success_rate",
        "success_low",
        "success_high",
        "stability",
    } <= set(table.columns)
    assert table.loc[0, "perturbed"] == 3 and table.loc[0, "starts"] == 3


def test_coin_flips_are_named():
    records = [record(start=0, status="optimal", objective=1.0, collision_free=True)]
    records += [
        record(start=0, perturbation=c, status="local_infeasibility" if c % 2 else "optimal", objective=1.0)
        for c in range(1, 9)
    ]
    assert coin_flips(records) == ["P1b Δ=0.1 ipopt: start 0 optimal, 4/8 perturbed copies agree"]


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "--problem", "P1a", "--starts", "0"], "--starts must be at least 1"),
        (["run", "--problem", "P1a", "--perturbed", "-1"], "--perturbed must be 0 or more"),
        (["run", "--problem", "P1a", "--starts", "60000", "--perturbed", "40001"], "100,001 solves"),
        (["table", "RUN", "--table", "4"], "Invalid value for '--table'"),
    ],
)
def test_bad_input(args, words, tmp_path, capsys):
    args = [str(tmp_path) if a == "RUN" else a for a in args]
    if args[0] == "run":
        args += ["--out", str(tmp_path / "out")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "line, words",
    [("starts = 0", "starts"), ("perturbed = -1", "perturbed"), ('perturbed = "8"', "perturbed")],
)
def test_bad_config(line, words, tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text(f'problems = ["P1a"]\nsolvers = ["ipopt"]\n{line}\n')
    assert main(["bench", "--config", str(config), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_too_many_planned_solves_are_refused_with_the_count(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P2a"]\nsolvers = ["ipopt", "snopt"]\nstarts = 20000\nperturbed = 5001\n'
    )
    assert load_config(config).check_size(None, force=True) == 100_004
    assert main(["bench", "--config", str(config), "--out", str(tmp_path / "out")]) == 2
    assert "100,004 solves" in capsys.readouterr().err and not (tmp_path / "out").exists()


def test_robustness_config_is_the_issue_s():
    config = load_config(Path("configs/robustness.toml"))
    assert config.starts == 8 and config.perturbed == 8 and set(config.dts) == {0.05, 0.025}
    assert set(config.solvers) == {"ipopt-lbfgs", "ipopt", "snopt", "bonmin", "uno-filtersqp", "nlopt-slsqp"}
    assert sum(cell[3] for cell in config.planned()) == 12 * 6 * 16
    assert math.isfinite(config.time_limit_s) and json.dumps(config.problems, default=str)


def test_regress_and_tables_take_start_0_unperturbed():
    from aros_bench.report.regress import baseline_rows
    from aros_bench.report.tables import render

    records = [record(status="optimal", objective=1.0, collision_free=True)]
    records += [record(perturbation=c, status="failed", objective=None, x=None) for c in (1, 2)]
    rows = baseline_rows(records)
    assert len(rows) == 1 and rows.loc[0, "status"] == "optimal"
    cells = pd.read_csv(io.StringIO(render(records, table=2, fmt="csv")))
    assert list(cells["status"]) == ["optimal"]
