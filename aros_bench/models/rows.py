"""The rows of Pa and Pb, in docs/model.md's order, over any number type.

The Pyomo builders turn these rows into Constraint components; verification evaluates the
same rows with numpy floats. Each row is `lower ≤ body ≤ upper` (None: no bound).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from ..problem.instance import Instance
from ..problem.motion import joint_at
from ..robot.frames import MathOps, Scalar
from ..robot.kinematics import NUMPY, posture
from .geometry import ORIENTATION_TOLERANCE, ellipsoid_margin, orientation_error, palm_residual


@dataclass(frozen=True)
class Row:
    block: str  # the Pyomo component: position, orientation, obstacle, joint_limit, ...
    index: tuple
    body: Scalar
    lower: float | None
    upper: float | None


def _joint_limit_rows(instance: Instance, theta: Sequence[Scalar], block: str) -> list[Row]:
    robot = instance.scene.robot
    rows = []
    for j in instance.limited_joints:
        rows.append(Row(block, (j, "low"), theta[j - 1], float(robot.theta_min_rad[j - 1]), None))
        rows.append(Row(block, (j, "high"), theta[j - 1], None, float(robot.theta_max_rad[j - 1])))
    return rows


def final_posture_rows(instance: Instance, theta_f: Sequence[Scalar], ops: MathOps) -> list[Row]:
    """Pa: position x, y, z; orientation; obstacles × spheres; joint limits (docs/model.md §7)."""
    scene = instance.scene
    body = posture(scene.robot, theta_f, ops)
    rows = [
        Row("position", (axis,), value, 0.0, 0.0)
        for axis, value in zip(
            "xyz", palm_residual(body.hand, instance.grip.palm_distance_mm, scene.target), strict=True
        )
    ]
    rows.append(
        Row(
            "orientation",
            (),
            orientation_error(body.hand, scene.target, scene.grip_type),
            None,
            ORIENTATION_TOLERANCE,
        )
    )
    for obj in scene.obstacles:
        for s, (centre, radius) in enumerate(body.spheres, start=1):
            rows.append(
                Row(
                    "obstacle",
                    (obj.name, s),
                    ellipsoid_margin(centre, radius, obj, scene.obstacle_clearance_mm),
                    1.0,
                    None,
                )
            )
    rows.extend(_joint_limit_rows(instance, theta_f, "joint_limit"))
    return rows


def target_clearance_mm(instance: Instance, tau: Scalar) -> Scalar:
    """ε(τ) = ε0 (1 − τ): shrinks to zero at the grasp."""
    return instance.scene.target_clearance0_mm * (1.0 - tau)


def trajectory_point(instance: Instance, tau: Scalar, theta_b: Sequence[Scalar], ops: MathOps) -> list:
    """θ(τ) for every joint (ARoS: 11), each value named through ops."""
    theta0 = instance.scene.robot.theta_home_rad
    return [
        ops.keep(
            "theta",
            (j,),
            joint_at(tau, float(theta0[j - 1]), float(instance.final_posture_rad[j - 1]), theta_b[j - 1]),
        )
        for j in instance.joints
    ]


def bounce_point_rows(
    instance: Instance, tau: Scalar, theta: Sequence[Scalar], ops: MathOps
) -> tuple[list[Row], list[Row]]:
    """Pb's rows at one interior time point: (joint limits, obstacles then target × spheres)."""
    scene = instance.scene
    body = posture(scene.robot, theta, ops)
    limits = _joint_limit_rows(instance, theta, "joint_limit")
    objects = [(obj, scene.obstacle_clearance_mm) for obj in scene.obstacles]
    objects.append((scene.target, target_clearance_mm(instance, tau)))
    clear = [
        Row("obstacle", (obj.name, s), ellipsoid_margin(centre, radius, obj, eps), 1.0, None)
        for obj, eps in objects
        for s, (centre, radius) in enumerate(body.spheres, start=1)
    ]
    return limits, clear


def bounce_posture_rows(instance: Instance, theta_b: Sequence[Scalar], ops: MathOps) -> list[Row]:
    """Pb: joint limits (t, joint); obstacles and target (t, object, sphere); θb9 − θb10 = 0;
    bounds of θb (docs/model.md §8). Time runs outermost within each block."""
    limits: list[Row] = []
    clear: list[Row] = []
    for t in instance.bounce_grid.interior:
        at = ops.at((t,))
        tau = instance.bounce_grid.tau(t)
        theta = trajectory_point(instance, tau, theta_b, at)
        point_limits, point_clear = bounce_point_rows(instance, tau, theta, at)
        limits.extend(Row(r.block, (t, *r.index), r.body, r.lower, r.upper) for r in point_limits)
        clear.extend(Row(r.block, (t, *r.index), r.body, r.lower, r.upper) for r in point_clear)
    return [*limits, *clear, *bounce_tail_rows(instance, theta_b)]


def bounce_tail_rows(instance: Instance, theta_b: Sequence[Scalar]) -> list[Row]:
    """Pb's rows that belong to no time point: θb9 − θb10 = 0 (a Barrett hand), then the bounds of θb."""
    coupling = [
        Row("finger_coupling", (), theta_b[j - 1] - theta_b[k - 1], 0.0, 0.0) for j, k in instance.coupled
    ]
    return [*coupling, *_joint_limit_rows(instance, theta_b, "bounce_limit")]


def model_rows(instance: Instance, x: Sequence[Scalar], ops: MathOps) -> list[Row]:
    if instance.part == "a":
        return final_posture_rows(instance, x, ops)
    return bounce_posture_rows(instance, x, ops)


def model_size(instance: Instance) -> tuple[int, int]:
    """(n_vars, M) of build_model's model without building it (Pyomo takes seconds): the free joints,
    and the rows above evaluated with floats at the start. Pb's rows are the same at every interior
    instant, so one instant's rows are counted and multiplied."""
    x = list(instance.start_rad)
    n_vars = len(instance.free_joints)
    if instance.part == "a":
        return n_vars, len(final_posture_rows(instance, x, NUMPY))
    interior = instance.bounce_grid.interior
    per_instant = 0
    if interior:
        tau = instance.bounce_grid.tau(interior[0])
        limits, clear = bounce_point_rows(instance, tau, trajectory_point(instance, tau, x, NUMPY), NUMPY)
        per_instant = len(limits) + len(clear)
    return n_vars, len(interior) * per_instant + len(bounce_tail_rows(instance, x))


WORKING_MARGIN = 1e-4  # an adaptive working-set row asks for margin ≥ 1 + this (docs/continuous.md §1)


def working_row_index(instance: Instance, sphere: int, object_name: str) -> int:
    """Where the row of (sphere or joint, object or joint side) sits among `bounce_point_rows`'
    rows at one instant (joint limits, then objects × spheres)."""
    if object_name in ("joint_low", "joint_high"):
        return 2 * instance.limited_joints.index(sphere) + (object_name == "joint_high")
    names = [*(obj.name for obj in instance.scene.obstacles), instance.scene.target.name]
    n_spheres = instance.scene.robot.n_spheres
    return 2 * len(instance.limited_joints) + names.index(object_name) * n_spheres + sphere - 1


def working_rows(
    instance: Instance, keys: Sequence[tuple[float, int, str]], theta_b: Sequence[Scalar], ops: MathOps
) -> list[Row]:
    """The adaptive working set's rows: for each (τ, sphere, object), that row of Pb at τ, a
    clearance row asking for 1 + WORKING_MARGIN (block "working", index k = 1, 2, …)."""
    found = []
    for k, (tau, sphere, object_name) in enumerate(keys, start=1):
        at = ops.at(("working", k))
        theta = trajectory_point(instance, tau, theta_b, at)
        limits, clear = bounce_point_rows(instance, tau, theta, at)
        row = [*limits, *clear][working_row_index(instance, sphere, object_name)]
        lower = 1.0 + WORKING_MARGIN if row.block == "obstacle" else row.lower
        found.append(Row("working", (k,), row.body, lower, row.upper))
    return found
