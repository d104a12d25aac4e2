"""Determinism, Ctrl-C during a sweep, and random scenes (docs/harness.md, issue on robustness)."""

import json
import math
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import reference_fk
from support.interruptible import WAIT_S, finish, sigint_default, solve_workers, wait_for

from aros_bench.cli.app import main
from aros_bench.judge.status import STATUSES
from aros_bench.store.reading import read_records
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep

DETERMINISTIC = ["ipopt", "ipopt-lbfgs", "uno-filtersqp", "scipy-slsqp", "nlopt-slsqp", "snopt", "bonmin"]


def test_same_sweep_twice_gives_the_same_objectives(tmp_path):
    config_file = tmp_path / "c.toml"
    config_file.write_text(
        'problems = ["P2a", "P4a", "P1b"]\ndts = [0.1]\nsolvers = ' + json.dumps(DETERMINISTIC) + "\n"
    )
    config = load_config(config_file)
    runs = []
    for name in ("one", "two"):
        Sweep(config, tmp_path / name, jobs=1, repeats=None, resume=False).execute()
        runs.append({(r["problem"], r["solver"]): r for r in read_records(tmp_path / name)})
    assert runs[0].keys() == runs[1].keys() and len(runs[0]) == 3 * len(DETERMINISTIC)
    for key, first in runs[0].items():
        second = runs[1][key]
        if "time_limit" in (first["status"], second["status"]):
            continue
        assert first["status"] == second["status"], key
        if first["objective"] is None:
            assert second["objective"] is None, key
        else:
            assert math.isclose(first["objective"], second["objective"], rel_tol=1e-12, abs_tol=1e-12), key


def test_ctrl_c_keeps_finished_records_and_resume_completes(tmp_path):
    config_file = tmp_path / "c.toml"
    # fast solves first, then slow ones that are still running when the interrupt comes (10 CPU
    # seconds each at most: --resume runs them all again on a machine that may be loaded)
    config_file.write_text(
        'problems = ["P1a", "P2a", "P4b"]\ndts = [0.025]\n'
        'solvers = ["ipopt", "scipy-trust-constr"]\ntime_limit_s = 10\n'
    )
    out = tmp_path / "run"
    command = [
        sys.executable,
        "-m",
        "aros_bench",
        "bench",
        "--config",
        str(config_file),
        "--out",
        str(out),
    ]
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=sigint_default
    )

    def running_a_4th() -> list:
        return solve_workers(proc.pid) if len(read_records(out)) >= 3 else []

    workers = wait_for("3 records and the solve worker of a 4th job", running_a_4th, proc)
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the sweep to exit after SIGINT")
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    kept = read_records(out)
    assert 3 <= len(kept) < 6
    lines = (out / "records.jsonl").read_text().splitlines()
    assert all(json.loads(line) for line in lines)  # every line whole
    assert not [w for w in workers if w.alive], "a solve worker outlived the sweep"
    resumed = subprocess.run([*command, "--resume"], capture_output=True, text=True, timeout=WAIT_S)
    assert resumed.returncode == 0, resumed.stderr
    final = read_records(out)
    keys = [(r["problem"], r["N_T"], r["solver"]) for r in final]
    assert len(final) == 6 and len(set(keys)) == 6


coordinate = st.floats(-200.0, 200.0)
size = st.floats(5.0, 80.0)


@st.composite
def scene_text(draw):
    grip = draw(st.sampled_from(["side", "above"]))
    closure = draw(st.sampled_from(["full", "precision"]))
    target = [-550.0 + draw(coordinate), 450.0 + draw(coordinate), 1050.0 + draw(st.floats(-60, 100))]
    half = [draw(size), draw(size), draw(st.floats(5.0, 100.0))]
    lines = [
        'name = "R"',
        "[target]",
        f"position = {target}",
        f"half_size = {half}",
        f"rpy = [{draw(st.floats(-180, 180))}, 0.0, 0.0]",
        "[grip]",
        f'type = "{grip}"',
        f'closure = "{closure}"',
    ]
    for _ in range(draw(st.integers(0, 2))):
        centre = [-500.0 + draw(coordinate), 400.0 + draw(coordinate), 1060.0 + draw(st.floats(-50, 50))]
        lines += ["[[obstacles]]", f"position = {centre}", f"half_size = {[draw(size)] * 2 + [60.0]}"]
    return "\n".join(lines) + "\n"


@settings(
    max_examples=30,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(text=scene_text(), part=st.sampled_from(["a", "b"]))
def test_random_scenes(tmp_path, capsys, text, part):
    folder = Path(tempfile.mkdtemp(dir=tmp_path))
    scene = folder / "scene.toml"
    scene.write_text(text)
    out = folder / "run"
    args = [
        "run",
        "--scene",
        str(scene),
        "--part",
        part,
        "--solver",
        "ipopt",
        "--time-limit",
        "20",
        "--out",
        str(out),
        "--json",
    ]
    if part == "b":
        args += ["--dt", "0.5"]
    capsys.readouterr()
    code = main(args)
    captured = capsys.readouterr()
    if code == 2:  # bad input: one line, nothing written
        assert len(captured.err.strip().splitlines()) == 1, captured.err
        assert not out.exists()
        return
    records = read_records(out)
    assert records
    nothing_solved = all(r["status"] in ("skipped", "not_installed") for r in records)
    assert code == (1 if nothing_solved else 0), captured.err  # 1: nothing was solved, and why
    if nothing_solved:
        assert "nothing was solved" in captured.err
    for record in records:
        assert record["status"] in STATUSES
        if record["status"] == "optimal" and record["part"] == "a":
            _assert_final_posture_rows_hold(scene, record)


def _assert_final_posture_rows_hold(scene_file, record):
    """Re-check an `optimal` Pa with the test-only 4×4 kinematics: palm on target, clear of obstacles."""
    from aros_bench.problem.grip import grip_geometry
    from aros_bench.problem.scene import load_scene

    scene = load_scene(scene_file)
    theta = np.array(record["x"])
    frames = reference_fk.arm(scene.robot, theta)
    hand = frames[7]
    palm = grip_geometry(scene).palm_distance_mm
    residual = hand[:3, 3] + palm * hand[:3, 2] - np.array(scene.target.position_mm)
    assert np.max(np.abs(residual)) <= 1e-6
    centres = reference_fk.spheres(scene.robot, theta)
    radii = [75, 70, 65, 60, 55.5, 52.5] + [25, 20, 15, 10, 5] * 3
    for obstacle in scene.obstacles:
        R = obstacle.rotation
        inflated = np.array(obstacle.half_size_mm)[None, :] + np.array(radii)[:, None]
        scale = inflated + scene.obstacle_clearance_mm
        local = (centres - np.array(obstacle.position_mm)) @ R
        assert np.min(np.sum((local / scale) ** 2, axis=1)) >= 1 - 1e-6
    lo, hi = scene.robot.theta_min_rad, scene.robot.theta_max_rad
    assert np.all(theta >= lo - 1e-6) and np.all(theta <= hi + 1e-6)
