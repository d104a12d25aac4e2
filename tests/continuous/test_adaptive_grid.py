"""`--grid adaptive` and `--certify` from the command line and in sweeps: records, bad input, a
scene whose continuous problem has no solution, resume across grids."""

import json

import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO

from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.certificate import CERTIFY_TOL
from aros_bench.models.margins import RowKey, margins_at, row_values
from aros_bench.robot.kinematics import NUMPY, posture
from aros_bench.store.reading import read_records
from aros_bench.sweep.config import load_config

BAD_RUNS = [
    (["--problem", "P1b", "--grid", "wavy"], "--grid must be fixed or adaptive"),
    (["--problem", "P1a", "--grid", "adaptive"], "--grid adaptive is for a Pb"),
    (["--problem", "P1b", "--grid", "adaptive", "--max-rounds", "0"], "--max-rounds"),
    (["--problem", "P1b", "--grid", "adaptive", "--max-rounds", "1000000"], "--max-rounds"),
    (["--problem", "P1a", "--certify"], "--certify is for a Pb"),
]


@pytest.mark.parametrize(("args", "words"), BAD_RUNS, ids=[" ".join(args) for args, _ in BAD_RUNS])
def test_bad_input_is_one_line_and_exit_2(tmp_path, args, words):
    assert_one_line_exit_2(aros("run", *args, "--out", tmp_path / "out"), words)
    assert not (tmp_path / "out").exists()


BAD_KEYS = [
    ('grids = ["fixed", "curvy"]', "'curvy' is not a grid"),
    ('grids = ["adaptive"]\nmax_rounds = 0', "max_rounds"),
    ('grids = ["adaptive"]\nmax_rounds = 5000', "max_rounds"),
    ('grids = ["adaptive"]\nadaptive_dt = 0.3', "adaptive_dt"),
    ('grids = ["adaptive"]\ncertify = "yes"', "certify"),
]


@pytest.mark.parametrize(
    ("text", "words"),
    BAD_KEYS,
    ids=["curvy-grid", "max_rounds-0", "max_rounds-5000", "adaptive_dt-0.3", "certify-a-string"],
)
def test_bad_config_keys_are_one_line_and_exit_2(tmp_path, text, words):
    config = tmp_path / "c.toml"
    config.write_text(f'problems = ["P1b"]\ndts = [0.1]\nsolvers = ["uno-filtersqp"]\n{text}\n')
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", tmp_path / "out"), words)


def test_config_plans_fixed_at_every_dt_and_adaptive_once(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P1b"]\ndts = [0.1, 0.05]\nsolvers = ["uno-filtersqp"]\n'
        'grids = ["fixed", "adaptive"]\nadaptive_dt = 0.05\nmax_rounds = 12\ncertify = true\n'
    )
    loaded = load_config(config)
    cells = [(name, dt) for name, dt, *_ in loaded.planned()]
    assert cells == [("P1a", None), ("P1b", 0.1), ("P1b", 0.05), ("P1b adaptive", 0.05)]
    assert loaded.max_rounds == 12 and loaded.certify


def test_run_adaptive_writes_the_records_the_spec_names(tmp_path):
    out = tmp_path / "run"
    result = aros("run", "--problem", "P2b", "--grid", "adaptive", "--solver", "nlopt-slsqp", "--out", out)
    assert result.code == 0, result.err
    (record,) = read_records(out)
    assert record["grid"] == "adaptive" and record["dt"] == 0.1 and record["N_T"] == 10
    assert record["status"] == "optimal" and record["certified"] is True
    assert record["certified_min_margin"] >= 1 - CERTIFY_TOL
    assert record["rounds"] >= 2 and record["rows_final"] == record["rows_to_solver"]
    assert record["M"] > 768  # the paper's M at Δ = 0.1 plus the working set
    assert record["check_s"] > 0 and record["cpu_s"] > 0
    # the clock split: a planner pays the solves and the loop's own checks, never the judgement
    assert 0 < record["judge_s"] < record["check_s"] and record["plan_s"] > record["cpu_s"]
    loop_checks_s = record["plan_s"] - record["cpu_s"]
    assert record["check_s"] == pytest.approx(record["judge_s"] + loop_checks_s, rel=1e-9)
    # the working set's rows, recomputed here, hold at the final point
    instance = resolve_instance(resolve_scene("P2b", None, None)[0], "b", 0.1)
    keys = [RowKey(*row) for row in record["working_set"]]
    assert len(set(keys)) == len(keys)  # no row twice (the set only grows, never repeats)
    assert record["instants"] == sorted(record["instants"])
    assert {round(k.tau, 12) for k in keys} <= {round(t, 12) for t in record["instants"]}
    values = row_values(instance, keys, np.array(record["x"]))
    clear = np.array([not k.is_joint for k in keys])
    assert np.all(values[clear] >= 1 - 1e-6) and np.all(values[~clear] >= -1e-6)
    assert "certified" in result.out.splitlines()[0]  # the table shows the verdict


def test_a_scene_whose_start_posture_touches_an_obstacle_gets_a_clear_status(tmp_path):
    """θ(0) = θ0 whatever θb is: an obstacle within ε of the start posture makes the continuous
    problem infeasible (no grid point of a fixed Pb sits at τ = 0), and the loop says so instead
    of running. (A [reference] θf within ε of an obstacle is refused when the scene loads.)"""
    scene, _ = resolve_scene("P1b", None, None)
    instance = resolve_instance(scene, "b", 0.1)
    body = posture(scene.robot, list(scene.robot.theta_home_rad), NUMPY)
    elbow = np.array(body.spheres[1][0], dtype=float)  # sphere 2 (the elbow) at θ0
    text = (REPO / "problems" / "P1.toml").read_text()
    block = (
        f'\n[[obstacles]]\nname = "post"\n'
        f"position = [{float(elbow[0])!r}, {float(elbow[1])!r}, {float(elbow[2]) + 80.0!r}]\n"
        "rpy = [0.0, 0.0, 0.0]\nhalf_size = [10.0, 10.0, 10.0]\n"
    )
    head, _, tail = text.partition("\n[reference]")
    scene_file = tmp_path / "touching.toml"
    scene_file.write_text(head + block + "\n[reference]" + tail)
    touching = resolve_instance(resolve_scene(None, scene_file, "b")[0], "b", 0.1)
    assert margins_at(touching, np.array([0.0]), instance.final_posture_rad).min() < 1 - CERTIFY_TOL
    out = tmp_path / "run"
    result = aros(
        "run", "--scene", scene_file, "--part", "b", "--grid", "adaptive", "--solver", "uno-filtersqp",
        "--out", out,
    )  # fmt: skip
    assert result.code == 1  # nothing was solved
    (record,) = read_records(out)
    assert record["status"] == "skipped" and record["certified"] is False
    assert "no solution" in record["message"] and "τ = 0" in record["message"]


def test_a_sweep_resumes_across_grids_without_duplicates(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1b"]\ndts = [0.1]\nsolvers = ["uno-filtersqp"]\ngrids = ["fixed"]\n')
    out = tmp_path / "sweep"
    assert aros("bench", "--config", config, "--out", out).code == 0
    config.write_text(
        'problems = ["P1b"]\ndts = [0.1]\nsolvers = ["uno-filtersqp"]\ngrids = ["fixed", "adaptive"]\n'
    )
    result = aros("bench", "--config", config, "--out", out, "--resume")
    assert result.code == 0, result.err
    records = read_records(out)
    assert sorted(r["grid"] for r in records) == ["adaptive", "fixed"]
    fixed = next(r for r in records if r["grid"] == "fixed")
    assert fixed["certified"] is None and fixed["rounds"] is None
    lines = (out / "records.jsonl").read_text().splitlines()
    assert len(lines) == 2 and all(json.loads(line)["N_T"] == 10 for line in lines)


def test_plot_and_report_show_an_adaptive_record(tmp_path):
    out = tmp_path / "run"
    adaptive = ["--problem", "P1b", "--grid", "adaptive", "--solver", "uno-filtersqp"]
    assert aros("run", *adaptive, "--out", out).code == 0
    figs = tmp_path / "figs"
    args = [*adaptive, "--run", out, "--out", figs]
    result = aros("plot", *args)
    assert result.code == 0, result.err
    names = sorted(p.name for p in figs.glob("*.png"))
    assert names == [
        f"P1b_dt0.1_adaptive_uno-filtersqp_{k}.png" for k in ("joints", "margins", "scene", "speed")
    ]
    assert aros("report", out).code == 0
    page = (out / "report.md").read_text()
    assert "## Table 3: Pb in continuous time" in page and "adaptive from Δ=0.1" in page
    assert "No Pb records." in page  # Tables 1–2 take fixed grids only; this run has none
    assert f"`{out}` — 1 records" in page  # the run's summary counts every record, not Tables 1–2's
    assert_one_line_exit_2(aros("table", out, "--table", "3", "--starts", "best"), "start 0 only")
    assert "report-figures/P1b_dt0.1_adaptive_uno-filtersqp_margins.png" in page
    # verify recomputes the working set's rows and the certificate from the record alone
    verified = aros("verify", out)
    assert verified.code == 0, verified.output
    lines = (out / "records.jsonl").read_text().splitlines()
    tampered = json.loads(lines[0])
    tampered["certified"] = False
    (out / "records.jsonl").write_text(json.dumps(tampered) + "\n")
    verified = aros("verify", out)
    assert verified.code == 1 and "certified False → True" in verified.output


@pytest.mark.parametrize("problem", ["P1b", "P3b", "P4b"])
def test_the_scans_minima_are_the_rows_own_minima(problem):
    """local_minima refines each sampled minimum by parabolic steps: its τ and value are those of a
    fine brute-force search of the same row between the neighbouring samples (numpy kinematics)."""
    from aros_bench.models.margins import local_minima, numpy_rows, object_names
    from aros_bench.nlp.assembly import grid_rows
    from aros_bench.nlp.prepared import full_x, prepare

    prepared = prepare(resolve_instance(resolve_scene(problem, None, None)[0], "b", 0.1))
    instance, rng = prepared.instance, np.random.default_rng(3)
    checked = 0
    for _ in range(3):
        theta_b = full_x(instance, prepared.nlp.x0 + rng.normal(0.0, 0.3, size=prepared.nlp.n))
        taus = np.arange(1001) / 1000
        found = local_minima(instance, grid_rows(prepared.assembly, theta_b), taus, 1.03, 1e-3)
        fine_rows = numpy_rows(instance, theta_b)
        for key, value in found:
            if key.is_joint:
                continue
            fine = np.linspace(max(0.0, key.tau - 1e-3), min(1.0, key.tau + 1e-3), 20001)
            row = fine_rows(fine)[0][object_names(instance).index(key.object), key.sphere - 1]
            assert value <= row.min() + 1e-12, (key, value, row.min())  # no lower point was missed
            assert abs(fine[np.argmin(row)] - key.tau) <= 2e-7, key  # the fine grid's own spacing: 1e-7
            checked += 1
    assert checked >= 5


def test_the_certificate_is_computed_once_by_the_judgement(monkeypatch):
    """The loop stops on a clean scan and leaves the proof to the judgement: one certificate per
    adaptive solve (not the loop's and then the judgement's), and it proves the answer."""
    import aros_bench.models.certificate as certificate
    from aros_bench.judge.solve import solve_one
    from aros_bench.nlp.prepared import prepare

    calls, static_rows = [], certificate._static_rows  # every certify() starts there, however imported

    def counted(instance, theta_b):
        calls.append(theta_b)
        return static_rows(instance, theta_b)

    monkeypatch.setattr(certificate, "_static_rows", counted)
    prepared = prepare(resolve_instance(resolve_scene("P1b", None, None)[0], "b", 0.1))
    record = solve_one(prepared, "ipopt", None, 60.0, "test", grid="adaptive")
    assert record.certified and record.rounds >= 2
    assert len(calls) == 1 and np.allclose(calls[0], record.x)
    assert record.plan_s is not None and record.judge_s is not None and record.plan_s >= record.cpu_s


def test_a_first_round_on_the_finer_grid_finds_the_fine_grids_basin():
    """Round 1 on the fixed Δ = 0.05 grid (exchange.FIRST_DT) starts the loop where the fine grids
    go: on P1b uno-filtersqp reaches the fixed Δ = 0.005 objective's basin (0.0122, results/continuous)
    with it, and another one (0.0211) from the coarse round 1; both answers are certified."""
    from aros_bench.continuous.exchange import FIRST_DT, Loop
    from aros_bench.judge.independent import verify_point
    from aros_bench.nlp.prepared import full_x, prepare
    from aros_bench.solvers import registry
    from aros_bench.solvers.base import Limits

    prepared = prepare(resolve_instance(resolve_scene("P1b", None, None)[0], "b", 0.1))
    solver = registry.get("uno-filtersqp")
    objectives = {}
    for first_dt in (FIRST_DT, None):
        rounds = Loop(prepared, solver, solver.options.defaults, Limits(time_s=60.0), 30, first_dt).solve(
            prepared.nlp.x0
        )
        held = rounds.keys[: rounds.solved_rows]
        instants = np.array(sorted({*prepared.assembly.taus.tolist(), *(k.tau for k in held)}))
        check = verify_point(prepared.instance, full_x(prepared.instance, rounds.x), held, instants)
        assert check.certificate is not None and check.certificate.certified, first_dt
        objectives[first_dt] = check.objective
    assert objectives[FIRST_DT] < 0.013 < 0.02 < objectives[None], objectives


def test_one_round_is_one_round():
    """max_rounds = 1 solves the starting grid once: no finer round 1 before it."""
    from aros_bench.judge.solve import solve_one
    from aros_bench.nlp.prepared import prepare

    prepared = prepare(resolve_instance(resolve_scene("P1b", None, None)[0], "b", 0.1))
    record = solve_one(prepared, "uno-filtersqp", None, 60.0, "test", grid="adaptive", max_rounds=1)
    assert record.rounds == 1 and record.rows_final == prepared.nlp.m
    assert record.certified is False and "round limit" in record.message
