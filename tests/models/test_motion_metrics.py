"""The motion metrics of docs/motion.md, each against an independent second path: the plain numpy
kinematics sampled finely (polygon length, finite differences, the numerical max and min of each
joint), synthetic hand paths whose answers are known in closed form, and real P1b/P3b solutions;
then the record a real solve writes (conftest.py's shared P1b run), `aros-bench verify` on it, and
the motion table."""

import io
import json
import math

import numpy as np
import pandas as pd
import pytest
from support.cli import aros

from aros_bench.judge.solve import solve_one
from aros_bench.models import motion_metrics as mm
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.nlp.prepared import prepare
from aros_bench.problem.motion import posture_at
from aros_bench.report.format import EMPTY
from aros_bench.report.motion import motion
from aros_bench.report.motion_table import render_motion_table
from aros_bench.robot.kinematics import NUMPY, arm_frames

FINE = 100_000  # intervals of the brute-force samples
KEYS = ("straightness", "speed_peak_tau", "speed_skew", "jerk_cost", "joint_excursion_rad")


# ------------------------------------------------------------------------------------ brute force


def hand(instance, theta_b, taus):
    """H(τ) (3 × K mm) with the plain numpy kinematics: no Jets."""
    robot = instance.scene.robot
    theta = posture_at(taus, robot.theta_home_rad, instance.final_posture_rad, theta_b)
    return np.array([np.broadcast_to(c, taus.shape) for c in arm_frames(robot, theta, NUMPY)[7].p])


def brute_force(instance, theta_b) -> dict:
    """Every metric from samples: polygon length on 10⁵ segments; speed by central differences on
    the same points (step 1e−5), its peak from a parabola through the three largest samples and its
    moments by the trapezoid rule; jerk by third differences on a grid of step 2e−4 (error O(h²),
    rounding ~1e−9 relative); each joint's max − min over 10⁵ + 1 instants."""
    taus = np.linspace(0.0, 1.0, FINE + 1)
    points = hand(instance, theta_b, taus)
    steps = np.linalg.norm(np.diff(points, axis=1), axis=0)
    length = steps.sum()
    distance = np.linalg.norm(points[:, -1] - points[:, 0])
    h = taus[1]
    speed = np.concatenate([[0.0], np.linalg.norm(points[:, 2:] - points[:, :-2], axis=0) / (2 * h), [0.0]])
    k = int(np.argmax(speed))
    a, b, c = speed[k - 1 : k + 2]
    peak = taus[k] + h * (a - c) / (2 * (a - 2 * b + c))
    mass = np.trapezoid(speed, taus)
    mean = np.trapezoid(taus * speed, taus) / mass
    variance = np.trapezoid((taus - mean) ** 2 * speed, taus) / mass
    skew = np.trapezoid((taus - mean) ** 3 * speed, taus) / (mass * variance**1.5)
    coarse = np.linspace(0.0, 1.0, 5001)
    step = coarse[1]
    wide = np.concatenate([[-step], coarse, [1.0 + step]])  # θ(τ) is defined beyond [0, 1] too
    p = hand(instance, theta_b, wide)
    third = (p[:, 3:] - 3 * p[:, 2:-1] + 3 * p[:, 1:-2] - p[:, :-3]) / step**3  # at cell midpoints
    jerk = (np.sum(third**2, axis=0) * step).sum()
    robot = instance.scene.robot
    joints = posture_at(taus, robot.theta_home_rad, instance.final_posture_rad, theta_b)
    theta = np.array([np.broadcast_to(v, taus.shape) for v in joints])
    return {
        "straightness": length / distance,
        "speed_peak_tau": peak,
        "speed_skew": skew,
        "jerk_cost": jerk,
        "joint_excursion_rad": theta.max(axis=1) - theta.min(axis=1),
    }


# ---------------------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def solutions():
    """ipopt's P1b and P3b at Δ = 0.1 (a second or two each)."""
    found = {}
    for name in ("P1", "P3"):
        scene, _ = resolve_scene(f"{name}b", None, None)
        instance = resolve_instance(scene, "b", 0.1)
        record = solve_one(prepare(instance), "ipopt", None, 60.0, "t")
        assert record.status == "optimal"
        found[name] = (instance, np.array(record.x), record)
    return found


# ------------------------------------------------------------------------------- real solutions


@pytest.mark.parametrize("name", ["P1", "P3"])
def test_metrics_agree_with_brute_force(solutions, name):
    instance, x, _ = solutions[name]
    exact = mm.motion_metrics(instance, x)
    brute = brute_force(instance, x)
    assert exact.straightness == pytest.approx(brute["straightness"], rel=1e-8)
    assert exact.speed_peak_tau == pytest.approx(brute["speed_peak_tau"], abs=1e-6)
    assert exact.speed_skew == pytest.approx(brute["speed_skew"], rel=1e-6)
    assert exact.jerk_cost == pytest.approx(brute["jerk_cost"], rel=1e-5)
    np.testing.assert_allclose(exact.joint_excursion_rad, brute["joint_excursion_rad"], rtol=0, atol=1e-8)
    # the brute-force max and min can only fall short of the exact extremes
    assert np.all(np.array(exact.joint_excursion_rad) >= brute["joint_excursion_rad"] - 1e-15)


@pytest.mark.parametrize("name", ["P1", "P3"])
def test_taylor_derivatives_match_finite_differences(solutions, name):
    """The Jets' velocity, acceleration and jerk against central differences of the numpy H."""
    instance, x, _ = solutions[name]
    robot = instance.scene.robot
    path = mm.hand_path(robot, robot.theta_home_rad, instance.final_posture_rad, x, 200)
    k = np.array([30, 77, 100, 151])
    t, h = path.taus[k], 1e-3
    at = {j: hand(instance, x, t + j * h) for j in (-2, -1, 0, 1, 2)}
    velocity = (at[1] - at[-1]) / (2 * h)
    acceleration = (at[1] - 2 * at[0] + at[-1]) / h**2
    jerk = (at[2] - 2 * at[1] + 2 * at[-1] - at[-2]) / (2 * h**3)
    np.testing.assert_allclose(path.position[:, k], at[0], atol=1e-9)
    for exact, approx in ((path.velocity, velocity), (path.acceleration, acceleration), (path.jerk, jerk)):
        scale = np.abs(exact).max()
        assert np.abs(exact[:, k] - approx).max() < 1e-4 * scale  # O(h²) differences


def test_the_grid_is_fine_enough(solutions):
    """Halving the Simpson grid changes nothing that matters (the error is O(h⁴))."""
    instance, x, _ = solutions["P3"]
    fine, half = mm.motion_metrics(instance, x), mm.motion_metrics(instance, x, mm.INTERVALS // 2)
    for key in ("straightness", "speed_peak_tau", "speed_skew", "jerk_cost"):
        assert getattr(half, key) == pytest.approx(getattr(fine, key), rel=1e-9)
    assert half.joint_excursion_rad == pytest.approx(fine.joint_excursion_rad, abs=1e-14)


def test_the_figures_carry_the_metrics(solutions):
    instance, x, _ = solutions["P1"]
    assert motion(instance, x).metrics == mm.motion_metrics(instance, x)


def test_a_wild_point_gives_nulls_not_a_crash(solutions):
    instance, x, _ = solutions["P1"]
    wild = x.copy()
    wild[0] = np.inf
    metrics = mm.motion_metrics(instance, wild)
    assert metrics.straightness is None and metrics.jerk_cost is None
    assert metrics.joint_excursion_rad is None


# ------------------------------------------------------------------------------ synthetic paths


def test_a_straight_minimum_jerk_path_gives_the_reference_values():
    distance = 300.0
    metrics = mm.path_metrics(mm.minimum_jerk_path(distance))
    assert metrics.straightness == pytest.approx(1.0, abs=1e-11)
    assert metrics.speed_peak_tau == pytest.approx(0.5, abs=1e-12)
    assert metrics.speed_skew == pytest.approx(0.0, abs=1e-12)
    assert metrics.jerk_cost == pytest.approx(720.0 * distance**2, rel=1e-10)
    assert metrics.speed_peak_mm_s == pytest.approx(1.875 * distance, rel=1e-10)
    assert mm.MINIMUM_JERK["jerk_per_D2"] == 720.0


def beta_path(early: bool, intervals: int = 998) -> mm.HandPath:
    """A straight path along y whose speed is the Beta(2, 4) density 20τ(1 − τ)³ (peak at τ = 1/4,
    between grid points for 998 intervals; skew √7/(2√8)), or its mirror image Beta(4, 2)."""
    P = np.polynomial.Polynomial
    speed = 20 * P([0, 1]) * P([1, -1]) ** 3 if early else 20 * P([0, 1]) ** 3 * P([1, -1])
    taus = mm.uniform_taus(intervals)
    series = [speed.integ(), speed, speed.deriv(), speed.deriv(2)]
    zero = np.zeros_like(taus)
    return mm.HandPath(taus, *(np.array([zero, 100.0 * f(taus), zero]) for f in series))


def test_skew_sign_convention_and_an_off_grid_peak():
    skew = math.sqrt(7) / (2 * math.sqrt(8))  # Beta(2, 4)
    early, late = mm.path_metrics(beta_path(True)), mm.path_metrics(beta_path(False))
    assert early.speed_peak_tau == pytest.approx(0.25, abs=1e-12)
    assert late.speed_peak_tau == pytest.approx(0.75, abs=1e-12)
    assert early.speed_skew == pytest.approx(skew, rel=1e-9)  # early peak, long deceleration: > 0
    assert late.speed_skew == pytest.approx(-skew, rel=1e-9)
    assert early.straightness == pytest.approx(1.0, abs=1e-10)  # Simpson on a quartic: O(h⁴)
    P = np.polynomial.Polynomial
    jerk = (100.0 * (20 * P([0, 1]) * P([1, -1]) ** 3).deriv(2)) ** 2
    exact = jerk.integ()(1.0) - jerk.integ()(0.0)
    assert early.jerk_cost == pytest.approx(exact, rel=1e-10)


def test_a_hand_that_does_not_move_has_no_shape():
    taus = mm.uniform_taus(10)
    still = np.zeros((3, taus.size)) + 1.0
    metrics = mm.path_metrics(mm.HandPath(taus, still, 0 * still, 0 * still, 0 * still))
    assert metrics.straightness is None and metrics.speed_peak_tau is None and metrics.jerk_cost == 0.0
    with pytest.raises(ValueError, match="even"):
        mm.uniform_taus(7)


# --------------------------------------------------------------------------- records and verify


def _records(out) -> list[dict]:
    return [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]


def test_a_real_solve_records_all_five(p1b_run, solutions):
    (record,) = _records(p1b_run)
    assert record["status"] == "optimal"
    assert all(record[k] is not None for k in KEYS)
    # ipopt's P1b at Δ = 0.1 is a wide detour (objective ≈ 2.49): the hand travels ≈ 5.5 times the
    # straight-line distance
    assert 1.0 <= record["straightness"] < 10.0
    assert 0.0 < record["speed_peak_tau"] < 1.0
    assert abs(record["speed_skew"]) < 2.0
    assert record["jerk_cost"] > 0.0
    excursion = record["joint_excursion_rad"]
    assert len(excursion) == 11 and min(excursion) >= 0.0 and excursion[7] == 0.0  # θ8 ≡ 0 in Pb
    assert excursion[8] == pytest.approx(excursion[9], abs=1e-12)  # θb9 = θb10, so θ9 ≡ θ10
    instance, x, _ = solutions["P1"]
    np.testing.assert_allclose(record["x"], x, atol=1e-6)  # the same solve, so the same metrics
    assert record["straightness"] == pytest.approx(mm.motion_metrics(instance, x).straightness, rel=1e-5)


def test_verify_agrees_then_catches_a_tampered_metric(p1b_run, tmp_path):
    assert "0 disagreements" in aros("verify", p1b_run).err
    for key, change in (("speed_skew", 1.01), ("joint_excursion_rad", None), ("jerk_cost", 1 + 1e-5)):
        (record,) = _records(p1b_run)
        if change is None:
            record[key][0] += 1e-3
        else:
            record[key] *= change
        out = tmp_path / key
        out.mkdir()
        (out / "records.jsonl").write_text(json.dumps(record) + "\n")
        result = aros("verify", out)
        assert result.code == 1, key
        assert key in result.output


def test_a_record_from_before_the_metrics_is_not_flagged(p1b_run, tmp_path):
    (record,) = _records(p1b_run)
    for key in KEYS:
        record[key] = None
    (tmp_path / "records.jsonl").write_text(json.dumps(record) + "\n")
    result = aros("verify", tmp_path)
    assert result.code == 0 and "0 disagreements" in result.err


# ----------------------------------------------------------------------------------- the table


def test_motion_table_in_three_formats(p1b_run):
    (record,) = _records(p1b_run)
    old = {**record, "solver": "snopt", **{k: None for k in KEYS}}
    pa = {**record, "part": "a", "problem": "P1a"}
    records = [record, old, pa, {**record, "repeat": 1}]
    text = render_motion_table(records, "markdown")
    lines = [line for line in text.splitlines() if line.startswith("| P1b")]
    assert len(lines) == 2  # Pa and repeats left out
    assert f"{record['straightness']:.3f}" in lines[0] and "ipopt" in lines[0]
    assert EMPTY in lines[1] and "720·D²/T⁵" in text and "Flash & Hogan 1985" in text
    table = pd.read_csv(io.StringIO(render_motion_table(records, "csv")))
    assert len(table) == 2 and table["straightness"].iloc[0] == pytest.approx(record["straightness"])
    assert table["joint_excursion_rad1"].iloc[0] == pytest.approx(record["joint_excursion_rad"][0])
    largest = math.degrees(max(record["joint_excursion_rad"]))
    assert table["excursion_max_deg"].iloc[0] == pytest.approx(largest)
    latex = render_motion_table(records, "latex")
    assert r"\begin{tabular}" in latex and r"\bottomrule" in latex and "Flash \\& Hogan" in latex
    assert "τ" not in latex and "Δ" not in latex and "θ" not in latex
    with pytest.raises(ValueError, match="format"):
        render_motion_table(records, "html")
    assert "No Pb records" in render_motion_table([pa], "markdown")
