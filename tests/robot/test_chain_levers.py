"""The certificate's motion bounds (robot/levers.py) from the Panda's chain, prismatic fingers
included: along random smooth motions, no sphere centre moves faster, or accelerates more, than
its bound given the joints' largest rates."""

import numpy as np

from aros_bench import problems_dir
from aros_bench.robot.kinematics import posture
from aros_bench.robot.levers import sphere_motion_bounds, sphere_radii
from aros_bench.robot.robot_file import load_robot


def test_panda_sphere_motion_bounds_hold_on_random_motions():
    panda = load_robot(problems_dir() / "panda.toml")
    rng = np.random.default_rng(11)
    lo, hi = panda.theta_min_rad, panda.theta_max_rad
    taus = np.linspace(0.0, 1.0, 4001)
    h = taus[1] - taus[0]
    for _ in range(6):
        # a quadratic in τ per joint from the middle half of its range, bending at most a quarter more
        span = hi - lo
        start, end = rng.uniform(lo + span / 4, hi - span / 4), rng.uniform(lo + span / 4, hi - span / 4)
        bend = rng.uniform(-1.0, 1.0, panda.n_joints) * span
        shape = start[:, None] + (end - start)[:, None] * taus + bend[:, None] * taus * (1 - taus)
        assert np.all(shape >= lo[:, None]) and np.all(shape <= hi[:, None])
        speed_j = np.abs(np.gradient(shape, h, axis=1)).max(axis=1) * (1 + 1e-3)
        accel_j = (
            np.abs(np.gradient(np.gradient(shape, h, axis=1), h, axis=1))[:, 2:-2].max(axis=1) * (1 + 1e-3)
            + 1e-9
        )
        body = posture(panda, list(shape))
        centres = np.array([[np.broadcast_to(v, taus.shape) for v in c] for c, _ in body.spheres])
        speed = np.linalg.norm(np.diff(centres, axis=2), axis=1) / h
        accel = np.linalg.norm(np.diff(centres, 2, axis=2), axis=1) / h**2
        v_bound, a_bound = sphere_motion_bounds(panda, speed_j[:, None], accel_j[:, None])
        assert v_bound.shape == (panda.n_spheres, 1) == (len(sphere_radii(panda)), 1)
        assert np.all(speed.max(axis=1) <= v_bound[:, 0] * (1 + 1e-6))
        assert np.all(accel[:, 2:-2].max(axis=1) <= a_bound[:, 0] * (1 + 1e-3))


def test_a_finger_sphere_bound_counts_the_slide():
    """With every arm joint still, a finger sphere moves exactly as fast as the fingers slide."""
    panda = load_robot(problems_dir() / "panda.toml")
    speed = np.zeros((panda.n_joints, 1))
    speed[-1] = 3.0  # mm per unit τ
    v_bound, a_bound = sphere_motion_bounds(panda, speed, np.zeros_like(speed))
    fingers = len(panda.arm_spheres)
    np.testing.assert_array_equal(v_bound[fingers:, 0], 3.0)
    np.testing.assert_array_equal(v_bound[:fingers, 0], 0.0)
    np.testing.assert_array_equal(a_bound[:, 0], 0.0)
