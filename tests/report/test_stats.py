"""Verdict statistics (report/stats.py, Table 4) recomputed from raw records by a second path, the
perturbed starts, `run`'s multi-start summary, and the bad input of issue 13."""

from __future__ import annotations

import io
import random
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.records import record

from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.nlp.prepared import PERTURBATION_RAD, job_start, prepare, start_points
from aros_bench.report.stats import COLUMNS, stats_rows, wilson_interval
from aros_bench.report.table4 import coin_flips
from aros_bench.store.reading import read_records
from aros_bench.sweep.config import load_config

STATUSES = [
    "optimal",
    "optimal",
    "optimal",
    "local_infeasibility",
    "iteration_limit",
    "feasible",
    "time_limit",
    "error",
]
CLASS = {"optimal": "solved", "feasible": "feasible", "not_installed": "absent", "skipped": "absent"}
TOL = (1e-6, 1e-6)
# Two scene files share the name P1 (a packaged scene and a variant): they are two instances.
SCENES = (
    ("P1", "/problems/P1.toml", "0" * 64),
    ("P1", "/elsewhere/P1.toml", "1" * 64),
    ("P2", "/p/P2.toml", "2" * 64),
)


def synthetic_run(seed: int) -> list[dict]:
    """Random records of four instances × three solvers: K = 8 starts (some with two repeats) and
    P = 8 perturbed copies of start 0; statuses (an error without a point, a time limit with a
    feasible one), objectives (some equal within the tolerance), collisions and CPU at random."""
    rng = random.Random(seed)
    records = []
    instances = [
        (*SCENES[0], "a", None),
        (*SCENES[1], "a", None),
        (*SCENES[2], "b", 0.05),
        (*SCENES[0], "b", 0.05),
    ]
    for scene, scene_file, sha, part, dt in instances:
        for solver in ("ipopt", "snopt", "uno-filtersqp"):
            base = rng.choice([1.0, 2.5, 7.0])
            for start, copy in [(s, None) for s in range(8)] + [(0, c) for c in range(1, 9)]:
                objective = base + rng.choice([0.0, 0.0, 3e-7, 0.5, 2.0])
                for repeat in range(rng.choice([1, 1, 2])):
                    status = rng.choice(STATUSES)  # a repeat may end otherwise: the best kind is shown
                    point = status != "error"
                    records.append(
                        record(
                            scene=scene,
                            scene_file=scene_file,
                            scene_sha256=sha,
                            part=part,
                            dt=dt,
                            solver=solver,
                            start=start,
                            perturbation=copy,
                            repeat=repeat,
                            status=status,
                            objective=objective if point else None,
                            x=[0.1 * i for i in range(11)] if point else None,
                            max_violation=1e-9 if point else None,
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
    """The tables' cell kind, best first: 0 optimal (Pb: collision-free), 1 optimal colliding,
    2 feasible (or a time limit with a feasible point), 3 local infeasibility, 4 other failures."""
    has_point = r["objective"] is not None and r["x"] is not None
    if r["status"] == "optimal" and has_point:
        return 0 if r["part"] == "a" or r["collision_free"] is True else 1
    if (r["status"] == "feasible" and has_point) or (r["status"] == "time_limit" and has_point):
        return 2
    return 3 if r["status"] == "local_infeasibility" else 4


def shown(r: dict) -> float | None:
    """The objective a table cell shows: none for a failure without a mark of its own."""
    return r["objective"] if kind(r) <= 3 else None


def label(r: dict, records: list[dict]) -> str:
    """A problem name shared by two scene files carries the file's name and digest."""
    shas = {o["scene_sha256"] for o in records if o["problem"] == r["problem"]}
    if len(shas) == 1:
        return r["problem"]
    return f"{r['problem']} ({Path(r['scene_file']).name} {r['scene_sha256'][:8]})"


def second_path(records: list[dict]) -> dict[tuple, dict]:
    """Every statistic again, with plain loops over the raw records."""
    found: dict[tuple, dict] = {}
    keys = {(r["scene_sha256"], r["problem"], r["dt"], r["solver"]) for r in records}
    for sha, problem, dt, solver in keys:
        mine = [
            r
            for r in records
            if (r["scene_sha256"], r["problem"], r["dt"], r["solver"]) == (sha, problem, dt, solver)
        ]

        def first(start, copy, mine=mine):
            group = [r for r in mine if r["start"] == start and r["perturbation"] == copy]
            return sorted(group, key=lambda r: (kind(r), r["repeat"]))[0], [r["cpu_s"] for r in group]

        starts = sorted({r["start"] for r in mine if r["perturbation"] is None})
        wins = [s for s in starts if kind(first(s, None)[0]) == 0]
        everyone = [
            first(
                r["start"],
                None,
                mine=[
                    o
                    for o in records
                    if (o["scene_sha256"], o["problem"], o["dt"], o["solver"])
                    == (sha, problem, dt, r["solver"])
                ],
            )[0]
            for r in records
            if (r["scene_sha256"], r["problem"], r["dt"]) == (sha, problem, dt) and r["perturbation"] is None
        ]
        solved = [r["objective"] for r in everyone if kind(r) == 0]
        best = min(solved) if solved else None
        at_best = sum(first(s, None)[0]["objective"] - best <= TOL[0] + TOL[1] * abs(best) for s in wins)
        cpus = sorted(float(np.median(first(s, None)[1])) for s in wins)
        zero = first(0, None)[0]
        agree = 0
        copies = sorted({r["perturbation"] for r in mine if r["perturbation"] is not None})
        for copy in copies:
            other = first(0, copy)[0]
            same_class = CLASS.get(other["status"], "failed") == CLASS.get(zero["status"], "failed")
            a, b = shown(other), shown(zero)
            close = (a is None and b is None) or (
                a is not None and b is not None and abs(a - b) <= TOL[0] + TOL[1] * abs(b)
            )
            agree += same_class and kind(other) == kind(zero) and close
        own = min(wins, key=lambda k: (first(k, None)[0]["objective"], k)) if wins else None
        found[(label(mine[0], records), dt, solver)] = {
            "own_best": None if own is None else (first(own, None)[0]["objective"], own),
            "start0_status": zero["status"],
            "successes": len(wins),
            "interval": wilson_by_roots(len(wins), len(starts)),
            "at_best": at_best,
            "median": cpus[len(cpus) // 2] if len(cpus) % 2 else sum(cpus[len(cpus) // 2 - 1 :][:2]) / 2,
            "iqr": float(pd.Series(cpus).quantile(0.75) - pd.Series(cpus).quantile(0.25))
            if len(cpus) > 1
            else None,
            "stability": agree / len(copies),
        }
    return found


@pytest.mark.parametrize("seed", range(6))
def test_every_statistic_agrees_with_a_second_path(seed):
    records = synthetic_run(seed)
    frame = stats_rows(records)
    expected = second_path(records)
    assert len(frame) == len(expected) == 12
    for _, row in frame.iterrows():
        dt = None if pd.isna(row["dt"]) else row["dt"]
        want = expected[(row["problem"], dt, row["solver"])]
        assert row["starts"] == 8 and row["perturbed"] == 8
        assert row["successes"] == want["successes"]
        assert row["success_rate"] == pytest.approx(want["successes"] / 8)
        assert (row["success_low"], row["success_high"]) == pytest.approx(want["interval"], abs=1e-9)
        assert row["at_best"] == want["at_best"]
        assert row["start0_status"] == want["start0_status"]
        if want["own_best"] is None:
            assert pd.isna(row["own_best_objective"]) and pd.isna(row["own_best_start"])
        else:
            assert (row["own_best_objective"], row["own_best_start"]) == want["own_best"]
        assert row["stability"] == pytest.approx(want["stability"])
        assert row["verdict"] == ("stable" if want["stability"] >= 7 / 8 else "coin-flip")
        if want["successes"]:
            assert row["cpu_median_s"] == pytest.approx(want["median"])
        else:
            assert pd.isna(row["cpu_median_s"])
        if want["iqr"] is not None:
            assert row["cpu_iqr_s"] == pytest.approx(want["iqr"])
        else:
            assert pd.isna(row["cpu_iqr_s"])  # no spread from a single success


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


def test_run_prints_a_summary_and_resume_adds_only_new_copies(tmp_path):
    out = tmp_path / "run"
    args = ["run", "--problem", "P1a", "--solver", "ipopt", "--starts", "3", "--perturbed", "2"]
    ran = aros(*args, "--out", out)
    assert ran.code == 0
    printed = ran.out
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
    every = aros(*args, "--out", tmp_path / "all", "--all-records")
    assert every.code == 0 and every.out.count("ipopt") == 5
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\nstarts = 1\nperturbed = 3\n')
    assert aros("bench", "--config", config, "--out", out, "--resume").code == 0
    again = read_records(out)
    assert len(again) == 6 and {r["perturbation"] for r in again[5:]} == {3}
    shown = aros("table", out, "--table", "stats", "--format", "csv")
    assert shown.code == 0
    table = pd.read_csv(io.StringIO(shown.out))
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
    assert coin_flips(records) == ["P1b Δ=0.1 ipopt: start 0 1.000000 (optimal), 4/8 perturbed copies agree"]


def test_a_verdict_is_the_cell_tables_show():
    """A copy that collides where start 0 does not changes Table 2's verdict (° appears); failed
    copies at other points do not (the cell is † whatever the point)."""
    clean = [record(start=0, status="optimal", objective=1.0, collision_free=True)]
    clean += [
        record(start=0, perturbation=c, status="optimal", objective=1.0, collision_free=False)
        for c in range(1, 9)
    ]
    failed = [record(start=0, status="iteration_limit", objective=5.0, max_violation=0.1)]
    failed += [
        record(start=0, perturbation=c, status="iteration_limit", objective=5.0 + c, max_violation=0.1)
        for c in range(1, 9)
    ]
    assert stats_rows(clean).loc[0, "agreeing"] == 0
    assert stats_rows(failed).loc[0, "agreeing"] == 8 and stats_rows(failed).loc[0, "verdict"] == "stable"


@pytest.mark.parametrize(
    "args, words",
    [
        (["run", "--problem", "P1a", "--starts", "0"], "--starts must be at least 1"),
        (["run", "--problem", "P1a", "--perturbed", "-1"], "--perturbed must be 0 or more"),
        (["run", "--problem", "P1a", "--starts", "60000", "--perturbed", "40001"], "100,001 solves"),
        (["table", "RUN", "--table", "5"], "Invalid value for '--table'"),
    ],
    ids=["no-starts", "negative-perturbed", "too-many-solves", "no-table-5"],
)
def test_bad_input(args, words, tmp_path):
    args = [str(tmp_path) if a == "RUN" else a for a in args]
    if args[0] == "run":
        args += ["--out", str(tmp_path / "out")]
    assert_one_line_exit_2(aros(*args), words)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "line, words",
    [("starts = 0", "starts"), ("perturbed = -1", "perturbed"), ('perturbed = "8"', "perturbed")],
)
def test_bad_config(line, words, tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(f'problems = ["P1a"]\nsolvers = ["ipopt"]\n{line}\n')
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", tmp_path / "out"), words)


def test_too_many_planned_solves_are_refused_with_the_count(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P2a"]\nsolvers = ["ipopt", "snopt"]\nstarts = 20000\nperturbed = 5001\n'
    )
    assert load_config(config).check_size(None, force=True) == 100_004
    refused = aros("bench", "--config", config, "--out", tmp_path / "out")
    assert refused.code == 2 and "100,004 solves" in refused.err and not (tmp_path / "out").exists()


def test_robustness_config_is_the_issue_s():
    config = load_config(Path("configs/robustness.toml"))
    assert config.starts == 8 and config.perturbed == 8 and set(config.dts) == {0.05, 0.025}
    assert set(config.solvers) == {"ipopt-lbfgs", "ipopt", "snopt", "bonmin", "uno-filtersqp", "nlopt-slsqp"}
    assert sum(cell[3] for cell in config.planned()) == 12 * 6 * 16
    assert config.time_limit_s == 20


def test_regress_and_tables_take_start_0_unperturbed():
    from aros_bench.report.regress import baseline_rows
    from aros_bench.report.tables import render

    records = [record(status="optimal", objective=1.0, collision_free=True)]
    records += [record(perturbation=c, status="failed", objective=None, x=None) for c in (1, 2)]
    rows = baseline_rows(records)
    assert len(rows) == 1 and rows.loc[0, "status"] == "optimal"
    cells = pd.read_csv(io.StringIO(render(records, table=2, fmt="csv")))
    assert list(cells["status"]) == ["optimal"]


def test_perturbed_copies_stay_out_of_table_3_the_motion_table_and_plot_run():
    from aros_bench.report.lookup import find_record
    from aros_bench.report.motion_table import rows as motion_rows
    from aros_bench.report.table3 import rows as table3_rows

    start0 = record(status="optimal", objective=1.0, collision_free=True, cpu_s=1.0, straightness=1.5)
    copies = [
        record(
            perturbation=c, status="failed", objective=9.0, collision_free=False, cpu_s=0.1, straightness=3.0
        )
        for c in (1, 2)
    ]
    both = [start0, *copies]  # a copy last, as under -j 2
    table3 = table3_rows(both)
    assert len(table3) == 1 and table3.loc[0, "cpu_s"] == 1.0 and table3.loc[0, "status"] == "optimal"
    assert len(motion_rows(both)) == 1
    found = find_record([*both, copies[0]], "P1b", "0" * 64, 0.1, "ipopt")
    assert found["perturbation"] is None


def test_the_best_known_objective_counts_every_repeat_as_starts_best_does():
    """f* is the lowest successful objective over every repeat, not only the repeat a cell shows."""
    from aros_bench.report.tables import render

    records = [
        record(start=0, repeat=0, status="optimal", objective=1.0, collision_free=True),
        record(start=0, repeat=1, status="optimal", objective=0.9, collision_free=True),
        record(start=1, repeat=0, status="optimal", objective=0.95, collision_free=True),
    ]
    row = stats_rows(records).iloc[0]
    assert row["best_objective"] == 0.9 and row["at_best"] == 0
    best = pd.read_csv(io.StringIO(render(records, table=2, fmt="csv", starts="best")))
    assert best.loc[0, "starts_at_best"] == row["at_best"]


def test_every_latex_table_is_plain_ascii_and_markdown_headings_stay_italic():
    """pdflatex without inputenc setup stops at a raw Unicode symbol (≥, −, Δ …); an f* in a
    markdown heading would end its italics."""
    from markdown_it import MarkdownIt

    for run, tables in (("results/robustness", ["1", "2", "stats", "motion"]), ("results/continuous", ["3"])):
        for table in tables:
            shown = aros("table", run, "--table", table, "--format", "latex")
            assert shown.code == 0
            text = shown.out
            assert text.isascii(), (table, sorted({ch for ch in text if not ch.isascii()}))
    shown = aros("table", "results/robustness", "--table", "stats")
    assert shown.code == 0
    html = MarkdownIt().render(shown.out)
    assert "<em>P1a (f* = 1.025086)</em>" in html


def test_table_4_is_the_verdict_statistics():
    """Item 11: the docs call it Table 4, so `--table 4` prints what `--table stats` does."""
    four = aros("table", "results/robustness", "--table", "4")
    stats = aros("table", "results/robustness", "--table", "stats")
    assert four.code == 0 and stats.code == 0
    assert four.out == stats.out and "Verdicts over K starts" in four.out
