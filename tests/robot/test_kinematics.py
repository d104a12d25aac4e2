import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support import reference_fk
from support.postures import random_postures

from aros_bench.models.geometry import ellipsoid_margin
from aros_bench.problem.grip import grip_geometry
from aros_bench.problem.scene import SceneObject, rotation_rpy
from aros_bench.robot.barrett import finger_aperture_mm
from aros_bench.robot.kinematics import posture


def test_home_posture_hand_matches_model_check_values(robot):
    hand = posture(robot, list(robot.theta_home_rad)).hand
    np.testing.assert_allclose(hand.p, (-220.0, 395.2, 1016.3), atol=0.06)
    np.testing.assert_allclose(hand.column(0), (0, 0, 1), atol=0.01)
    np.testing.assert_allclose(hand.column(2), (-0.79, -0.62, 0), atol=0.006)


def test_knuckles_at_zero_spread_in_hand_coordinates(robot):
    body = posture(robot, list(robot.theta_home_rad))
    R, H = np.array(body.hand.R), np.array(body.hand.p)
    local = [R.T @ (np.array(f["knuckle"]) - H) for f in body.fingers]
    np.testing.assert_allclose(local, [(-25, 50, 0), (25, 50, 0), (0, -50, 0)], atol=1e-9)


def test_rpy_convention():
    x_axis = rotation_rpy((math.pi / 2, 0.0, 0.0))[:, 0]
    z_axis = rotation_rpy((0.0, math.pi / 2, 0.0))[:, 2]
    np.testing.assert_allclose(x_axis, (0, 1, 0), atol=1e-15)
    np.testing.assert_allclose(z_axis, (1, 0, 0), atol=1e-15)


@pytest.mark.parametrize(
    ("name", "theta_star_deg", "palm_mm"),
    [("P1", 70.945, 25.0), ("P2", 70.945, 25.0), ("P3", 57.649, 98.337), ("P4", 57.649, 98.337)],
)
def test_grip_geometry_check_values(scenes, name, theta_star_deg, palm_mm):
    grip = grip_geometry(scenes[name])
    assert math.degrees(grip.theta_star_rad) == pytest.approx(theta_star_deg, abs=5e-4)
    assert grip.palm_distance_mm == pytest.approx(palm_mm, abs=5e-4)
    assert finger_aperture_mm(scenes[name].robot, grip.theta_star_rad) == pytest.approx(
        grip.aperture_mm, abs=1e-8
    )


def test_generic_kinematics_agrees_with_matrix_products(robot):
    for theta in random_postures(robot, 50):
        body = posture(robot, list(theta))
        frames = reference_fk.arm(robot, theta)
        for generic, matrix in zip(body.arm, frames, strict=True):
            np.testing.assert_allclose(np.array(generic.R, dtype=float), matrix[:3, :3], atol=1e-12)
            np.testing.assert_allclose(np.array(generic.p, dtype=float), matrix[:3, 3], atol=1e-9)
        centres = np.array([c for c, _ in body.spheres], dtype=float)
        np.testing.assert_allclose(centres, reference_fk.spheres(robot, theta), atol=1e-9)


def test_vectorised_evaluation_equals_one_by_one(robot):
    thetas = random_postures(robot, 7, seed=3)
    stacked = posture(robot, list(thetas.T))
    for k, theta in enumerate(thetas):
        single = posture(robot, list(theta))
        for (c_all, _), (c_one, _) in zip(stacked.spheres, single.spheres, strict=True):
            np.testing.assert_allclose([np.asarray(v)[k] for v in c_all], c_one, atol=1e-12)


def test_sphere_radii_in_model_order(robot):
    radii = [r for _, r in posture(robot, list(robot.theta_home_rad)).spheres]
    assert radii == [75, 70, 65, 60, 55.5, 52.5] + [25, 20, 15, 10, 5] * 3


angles = st.floats(-math.pi, math.pi)
coords = st.floats(-500, 500)


@settings(max_examples=60, deadline=None)
@given(
    rpy=st.tuples(angles, angles, angles),
    turn=angles,
    shift=st.tuples(coords, coords, coords),
    point=st.tuples(coords, coords, coords),
    sizes=st.tuples(*[st.floats(1, 200)] * 3),
    radius=st.floats(0, 80),
    eps=st.floats(0, 20),
)
def test_margin_invariant_under_common_rigid_motion(rpy, turn, shift, point, sizes, radius, eps):
    """Turning about world z and shifting both sphere and object leaves the margin as it was
    (a turn about z composes exactly with the object's roll)."""
    obj = SceneObject("o", (10.0, -20.0, 30.0), rpy, sizes)
    Q = rotation_rpy((turn, 0.0, 0.0))
    moved = SceneObject(
        "o", tuple(Q @ np.array(obj.position_mm) + shift), (rpy[0] + turn, rpy[1], rpy[2]), sizes
    )
    moved_point = tuple(Q @ np.array(point) + shift)
    before = ellipsoid_margin(point, radius, obj, eps)
    after = ellipsoid_margin(moved_point, radius, moved, eps)
    assert after == pytest.approx(before, rel=1e-7, abs=1e-9)


def test_margin_is_one_on_the_inflated_surface():
    obj = SceneObject("o", (0.0, 0.0, 0.0), (0.3, 0.2, 0.1), (40.0, 30.0, 20.0))
    axis = obj.rotation[:, 1]
    point = tuple(axis * (30.0 + 5.0 + 2.0))
    assert ellipsoid_margin(point, 5.0, obj, 2.0) == pytest.approx(1.0, rel=1e-12)
