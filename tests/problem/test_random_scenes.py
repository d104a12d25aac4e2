"""Random scenes: whatever a drawn scene holds, `run` answers with bad input in one line or records of
known statuses, and an optimal Pa holds its rows under a second, matrix-product kinematics."""

import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from support import reference_fk
from support.cli import aros, assert_one_line_exit_2

from aros_bench.judge.status import STATUSES
from aros_bench.store.reading import read_records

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
def test_random_scenes(tmp_path, text, part):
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
    captured = aros(*args)
    code = captured.code
    if code == 2:  # bad input: one line, nothing written
        assert_one_line_exit_2(captured)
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
