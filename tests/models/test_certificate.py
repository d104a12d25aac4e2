"""The continuous-time certificate against brute force, against a sphere that grazes an object
between every instant a sampled check looks at, and against fuzzed specks and needles planted where a
1/1000 grid misses them (the fault campaign's attack of issue 22, kept as a standing test)."""

import dataclasses

import numpy as np
import pytest

from aros_bench.judge.solve import solve_one
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.certificate import CERTIFY_TOL, certify, joint_rate_bounds
from aros_bench.models.geometry import ellipsoid_margin
from aros_bench.models.margins import joint_slacks, margins_at, row_values, theta_at
from aros_bench.nlp.prepared import prepare
from aros_bench.problem.scene import SceneObject
from aros_bench.robot.kinematics import NUMPY, posture
from aros_bench.robot.levers import sphere_motion_bounds

BRUTE_POINTS = 100_000


def instance_of(problem: str, dt: float = 0.1):
    scene, _ = resolve_scene(problem, None, None)
    return resolve_instance(scene, "b", dt)


def brute_minimum(instance, theta_b: np.ndarray) -> tuple[float, float]:
    """(smallest margin, smallest joint slack) over 10⁵ + 1 instants of [0, 1], in chunks."""
    least_margin, least_slack = np.inf, np.inf
    for chunk in np.array_split(np.linspace(0.0, 1.0, BRUTE_POINTS + 1), 20):
        least_margin = min(least_margin, float(margins_at(instance, chunk, theta_b).min()))
        slacks = joint_slacks(instance, theta_at(instance, chunk, theta_b))
        least_slack = min(least_slack, float(slacks.min()))
    return least_margin, least_slack


@pytest.fixture(scope="module")
def certified_p1b():
    """P1b's adaptive answer (uno-filtersqp from Δ = 0.1): certified by the loop."""
    prepared = prepare(instance_of("P1b"))
    record = solve_one(prepared, "uno-filtersqp", None, 60.0, "test", grid="adaptive")
    assert record.status == "optimal" and record.certified, record.message
    return prepared.instance, np.array(record.x), record


def test_the_adaptive_answer_is_certified_and_brute_force_agrees(certified_p1b):
    instance, theta_b, record = certified_p1b
    margin, slack = brute_minimum(instance, theta_b)
    assert margin >= 1 - CERTIFY_TOL
    assert margin >= record.certified_min_margin - 1e-12  # the bound is a lower bound
    assert slack >= -CERTIFY_TOL
    assert record.collision_free  # clearance 0 is weaker than the model's clearances
    assert record.rounds >= 2 and record.working_set
    grid = {round(i / instance.bounce_grid.n_steps, 12) for i in instance.bounce_grid.interior}
    assert grid <= {round(t, 12) for t in record.instants}
    assert record.rows_final == record.rows_to_solver


@pytest.mark.parametrize("problem", ["P1b", "P2b", "P3b", "P4b"])
@pytest.mark.parametrize("seed", [0, 1])
def test_certificate_verdicts_hold_under_brute_force(problem, seed):
    """θb at θ0 or random within its bounds: whatever the verdict, brute force confirms it."""
    instance = instance_of(problem)
    robot = instance.scene.robot
    rng = np.random.default_rng(seed)
    theta_b = robot.theta_home_rad + rng.uniform(-0.05, 0.05, 11) * seed
    theta_b[7], theta_b[9] = 0.0, theta_b[8]  # the rows of θb itself hold: the clearances decide
    certificate = certify(instance, theta_b)
    margin, slack = brute_minimum(instance, theta_b)
    if certificate.certified:
        assert margin >= certificate.min_margin - 1e-12 and margin >= 1 - CERTIFY_TOL
        assert slack >= -CERTIFY_TOL
    else:
        assert certificate.reason.startswith("violated"), certificate.reason
        (value,) = row_values(instance, [certificate.where], theta_b)  # the counterexample is real
        assert value < (0.0 if certificate.where.is_joint else 1.0) - CERTIFY_TOL / 2
        assert margin < 1 - CERTIFY_TOL or slack < -CERTIFY_TOL


def test_a_sphere_grazing_an_object_between_checked_instants_is_caught(certified_p1b):
    """A 1 mm obstacle placed so that a fingertip dips inside its clearance only for about 1e-4 of
    τ, between the instants j/1000 and off the certificate's starting samples: every sampled check
    passes, the certificate does not."""
    instance, theta_b, _ = certified_p1b
    tau_star = 0.4004  # not j/1000, not k/256
    robot = instance.scene.robot
    sphere = len(robot.arm_spheres) + len(robot.finger_spheres) - 1  # finger 1's tip sphere (0-based)

    def centre(tau: float) -> np.ndarray:
        body = posture(robot, list(theta_at(instance, np.array([tau]), theta_b)), NUMPY)
        return np.array([float(np.ravel(v)[0]) for v in body.spheres[sphere][0]])

    radius = body_radius = posture(robot, list(theta_b), NUMPY).spheres[sphere][1]
    velocity = (centre(tau_star + 1e-6) - centre(tau_star - 1e-6)) / 2e-6
    body = posture(robot, list(theta_at(instance, np.array([tau_star]), theta_b)), NUMPY)
    palm = np.array([float(np.ravel(v)[0]) for v in body.hand.p])
    away = centre(tau_star) - palm  # outwards from the hand, across the tip's path
    normal = away - velocity * (away @ velocity) / (velocity @ velocity)
    normal /= np.linalg.norm(normal)
    half = 1.0
    reach = half + radius + instance.scene.obstacle_clearance_mm
    placed = centre(tau_star) + normal * reach * (1 - 2e-5)  # margin 1 − 4e-5 at τ*
    graze = SceneObject("graze", tuple(placed), (0.0, 0.0, 0.0), (half, half, half))
    scene = dataclasses.replace(instance.scene, obstacles=(*instance.scene.obstacles, graze))
    grazed = dataclasses.replace(instance, scene=scene)
    assert body_radius > 0

    sampled = margins_at(grazed, np.arange(1, 1000) / 1000, theta_b)
    assert sampled.min() >= 1 - CERTIFY_TOL  # the dense grid misses it
    window = margins_at(grazed, tau_star + np.linspace(-1e-3, 1e-3, 20001), theta_b)
    assert window.min() < 1 - CERTIFY_TOL  # but it is there
    grazing = window[len(scene.obstacles) - 1, sphere]
    assert np.mean(grazing < 1 - CERTIFY_TOL) * 2e-3 < 1e-3  # and brief: shorter than 1/1000

    certificate = certify(grazed, theta_b)
    assert not certificate.certified
    assert certificate.where.object == "graze"
    assert abs(certificate.where.tau - tau_star) < 1e-3


def test_sphere_motion_bounds_hold(robot):
    """Finite-difference speed and acceleration of every sphere centre stay within the bounds, on
    random motions and intervals."""
    scene, _ = resolve_scene("P2b", None, None)
    instance = resolve_instance(scene, "b", 0.1)
    rng = np.random.default_rng(3)
    for _ in range(5):
        theta_b = rng.uniform(robot.theta_min_rad, robot.theta_max_rad)
        a = rng.uniform(0, 0.9)
        b = a + rng.uniform(0.01, 0.1)
        taus = np.linspace(a, b, 2001)
        h = taus[1] - taus[0]
        theta = theta_at(instance, taus, theta_b)
        body = posture(robot, list(theta), NUMPY)
        centres = np.array([[np.broadcast_to(v, taus.shape) for v in c] for c, _ in body.spheres])
        speed = np.linalg.norm(np.diff(centres, axis=2), axis=1) / h
        accel = np.linalg.norm(np.diff(centres, 2, axis=2), axis=1) / h**2
        joint_speed, joint_accel = joint_rate_bounds(instance, theta_b, np.array([a]), np.array([b]))
        v_bound, a_bound = sphere_motion_bounds(robot, joint_speed, joint_accel)
        assert np.all(speed.max(axis=1) <= v_bound[:, 0] * (1 + 1e-6))
        assert np.all(accel.max(axis=1) <= a_bound[:, 0] * (1 + 1e-3))


def test_the_certificate_of_a_fixed_grid_is_recorded(certified_p1b):
    instance, _, _ = certified_p1b
    prepared = prepare(instance)
    record = solve_one(prepared, "uno-filtersqp", None, 60.0, "test", certify_fixed=True)
    assert record.grid == "fixed" and record.certified is not None
    margin, slack = brute_minimum(instance, np.array(record.x))
    if record.certified:
        assert margin >= 1 - CERTIFY_TOL and slack >= -CERTIFY_TOL
    else:
        assert record.certified_min_margin < 1 - CERTIFY_TOL


def test_rows_that_do_not_depend_on_tau_are_part_of_the_certificate(certified_p1b):
    """A θb outside its bounds, or with θb9 ≠ θb10, is not certified even where every clearance
    holds."""
    instance, theta_b, _ = certified_p1b
    assert certify(instance, theta_b).certified
    for joint, shift in ((9, 1e-3), (2, 10.0)):
        moved = theta_b.copy()
        moved[joint - 1] += shift
        certificate = certify(instance, moved)
        assert not certificate.certified and certificate.reason.startswith("violated: θb")


def centre_at(instance, theta_b: np.ndarray, sphere: int, tau: float) -> np.ndarray:
    body = posture(instance.scene.robot, list(theta_at(instance, np.array([tau]), theta_b)), NUMPY)
    return np.array([float(np.ravel(v)[0]) for v in body.spheres[sphere][0]])


def plant(instance, theta_b: np.ndarray, rng: np.random.Generator):
    """A speck (1–5 mm) or a needle (1 mm × 20–60 mm, any orientation) beside a random sphere at a
    random τ between the instants j/1000, across its path, so that the sphere's margin there is
    1 − depth (depth 1e−6·3 to 1e−3). Margin ∝ distance², so the placement is exact."""
    spheres = posture(instance.scene.robot, list(theta_b), NUMPY).spheres
    sphere = int(rng.integers(len(spheres)))
    tau_star = (int(rng.integers(20, 980)) + float(rng.uniform(0.2, 0.8))) / 1000
    needle = rng.random() < 0.5
    half = (1.0, 1.0, float(rng.uniform(20, 60))) if needle else tuple(rng.uniform(1.0, 5.0, 3))
    rpy = tuple(rng.uniform(-np.pi, np.pi, 3))
    depth = float(10 ** rng.uniform(-5.5, -3))
    ahead, behind = (centre_at(instance, theta_b, sphere, tau_star + h) for h in (1e-6, -1e-6))
    velocity = (ahead - behind) / 2e-6
    direction = rng.normal(size=3)
    if np.linalg.norm(velocity) > 1e-9:  # across the path, where a grid is most likely to miss it
        direction -= velocity * (direction @ velocity) / (velocity @ velocity)
    direction /= np.linalg.norm(direction)
    scales = np.asarray(half) + spheres[sphere][1] + instance.scene.obstacle_clearance_mm
    along = SceneObject("probe", (0.0, 0.0, 0.0), rpy, half).rotation.T @ direction / scales
    distance = np.sqrt((1 - depth) / (along @ along))  # margin at centre + d·direction is d²·|along|²
    placed = tuple(centre_at(instance, theta_b, sphere, tau_star) + direction * distance)
    scene = dataclasses.replace(
        instance.scene, obstacles=(*instance.scene.obstacles, SceneObject("planted", placed, rpy, half))
    )
    return dataclasses.replace(instance, scene=scene), sphere, tau_star, depth


@pytest.mark.parametrize("seed", range(12))
def test_no_planted_violation_is_certified(certified_p1b, seed):
    """Fuzzed adversaries on a certified motion, each drawn until a check at every j/1000 misses it:
    the violation is real by construction, and the certificate must never certify it."""
    instance, theta_b, _ = certified_p1b
    rng = np.random.default_rng(1000 + seed)
    on_grid = posture(
        instance.scene.robot, list(theta_at(instance, np.arange(1, 1000) / 1000, theta_b)), NUMPY
    )
    clearance = instance.scene.obstacle_clearance_mm
    for _ in range(500):
        grazed, sphere, tau_star, depth = plant(instance, theta_b, rng)
        obj = grazed.scene.obstacles[-1]  # the rest hold on the grid: the motion is certified
        if min(ellipsoid_margin(c, r, obj, clearance).min() for c, r in on_grid.spheres) >= 1 - CERTIFY_TOL:
            break
    else:
        pytest.fail("no plant in 500 draws slipped past the 1/1000 grid: the fuzz has lost its edge")
    planted = len(grazed.scene.obstacles) - 1
    (there,) = margins_at(grazed, np.array([tau_star]), theta_b)[planted, sphere]
    assert there == pytest.approx(1 - depth, abs=1e-9)  # the violation is there

    certificate = certify(grazed, theta_b)
    assert not certificate.certified, (sphere, tau_star, depth)
    assert certificate.reason.startswith("violated"), certificate.reason
    (value,) = row_values(grazed, [certificate.where], theta_b)  # its counterexample is real
    assert value < (0.0 if certificate.where.is_joint else 1.0) - CERTIFY_TOL / 2
