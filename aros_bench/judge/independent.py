"""Independent judgement of a solver's answer: every model row recomputed with the numpy
kinematics (models/feasibility.py, not the compiled NLP) and, for Pb, the dense continuous-time
check of docs/model.md §11, whose margins the figures draw too, and the motion metrics of
docs/motion.md (models/motion_metrics.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.ma  # np.unique imports it on first use: loaded once here, not in each forked worker

from ..models.certificate import CERTIFY_TOL, Certificate, certify
from ..models.feasibility import FEAS_TOL, objective_value, row_violations, violation
from ..models.geometry import ellipsoid_margin
from ..models.margins import RowKey, joint_slacks, margins_at, object_names, row_values, theta_at
from ..models.motion_metrics import MotionMetrics, motion_metrics
from ..problem.instance import Instance
from ..problem.motion import posture_at
from ..robot.kinematics import NUMPY, Posture, posture

COLLISION_TOL = 1e-6
DENSE_POINTS = 1000


@dataclass(frozen=True)
class DenseCheck:
    min_margin: float
    where: dict  # {tau, sphere, object}
    joint_excess_rad: float
    collision_free: bool


@dataclass(frozen=True)
class Verification:
    objective: float
    max_violation: float
    worst_row: str
    feasible: bool
    dense: DenseCheck | None
    certificate: Certificate | None = None  # when asked for (Pb)
    metrics: MotionMetrics | None = None  # Pb: how human-like the motion is (docs/motion.md)


def dense_taus(instance: Instance) -> np.ndarray:
    """τ = j/1000 (j = 1 … 999) and the interior grid points."""
    grid = np.arange(1, DENSE_POINTS) / DENSE_POINTS
    points = instance.bounce_grid.interior_taus
    return np.unique(np.concatenate([grid, points]))


def posture_at_many(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> list[np.ndarray]:
    """θ(τ) for many τ at once: one array per joint."""
    theta0 = instance.scene.robot.theta_home_rad
    return [
        np.broadcast_to(value, taus.shape)
        for value in posture_at(taus, theta0, instance.final_posture_rad, theta_b)
    ]


def clearance_margins(instance: Instance, body: Posture, count: int) -> tuple[list[str], np.ndarray]:
    """(object names, margins[object, sphere, k]) at clearance 0: obstacles then the target; a
    sphere is clear of an object iff its margin is ≥ 1."""
    objects = [*instance.scene.obstacles, instance.scene.target]
    margins = np.array(
        [
            [
                np.broadcast_to(ellipsoid_margin(centre, radius, obj, 0.0), (count,))
                for centre, radius in body.spheres
            ]
            for obj in objects
        ]
    )
    return [obj.name for obj in objects], margins


def dense_check(instance: Instance, theta_b: np.ndarray) -> DenseCheck:
    """Margins on τ = j/1000 and the grid points, clearance 0, target included; joint excess
    over all 11 joints."""
    robot = instance.scene.robot
    taus = dense_taus(instance)
    theta = np.array(posture_at_many(instance, taus, theta_b))  # 11 × K
    names, margins = clearance_margins(instance, posture(robot, list(theta), NUMPY), taus.size)
    o, s, k = np.unravel_index(int(np.argmin(margins)), margins.shape)
    low = robot.theta_min_rad[:, None] - theta
    high = theta - robot.theta_max_rad[:, None]
    least = float(margins[o, s, k])
    return DenseCheck(
        min_margin=least,
        where={"tau": float(taus[k]), "sphere": int(s) + 1, "object": names[o]},
        joint_excess_rad=float(max(0.0, low.max(), high.max())),
        collision_free=least >= 1.0 - COLLISION_TOL,
    )


def working_violations(instance: Instance, x: np.ndarray, working: list[RowKey]) -> tuple[float, str]:
    """Largest scaled violation of an adaptive working set's rows at x, recomputed with numpy and
    judged against the model's bounds (margin ≥ 1, slack ≥ 0), not the 1 + WORKING_MARGIN the
    loop asks the solver for."""
    values = row_values(instance, working, x)
    robot = instance.scene.robot
    worst, name = 0.0, ""
    for key, value in zip(working, values, strict=True):
        if key.is_joint:
            limits = robot.theta_min_rad if key.object == "joint_low" else robot.theta_max_rad
            excess = violation(float(value), 0.0, None) / max(1.0, abs(float(limits[key.sphere - 1])))
        else:
            excess = violation(float(value), 1.0, None)
        if excess > worst:
            worst, name = excess, f"working[τ={key.tau:.6f}, {key.sphere}, {key.object}]"
    return worst, name


def ends_violated(instance: Instance) -> str:
    """Why no θb can make Pb hold in continuous time, or "": θ(0) = θ0 and θ(1) = θf whatever θb
    is, so a row broken there is broken near there too."""
    ends = np.array([0.0, 1.0])
    theta_b = instance.start_rad
    margins = margins_at(instance, ends, theta_b)
    slacks = joint_slacks(instance, theta_at(instance, ends, theta_b))
    names = object_names(instance)
    for k, tau in enumerate(ends):
        o, s = np.unravel_index(int(np.argmin(margins[..., k])), margins.shape[:2])
        if margins[o, s, k] < 1.0 - CERTIFY_TOL:
            posture = "θ0" if tau == 0 else "θf"
            return (
                f"the continuous-time problem has no solution: at τ = {tau:g} (θ = {posture}, whatever θb) "
                f"sphere {s + 1} is within the clearance of {names[o]} (margin {margins[o, s, k]:.6g} < 1)"
            )
        if slacks[..., k].min() < -CERTIFY_TOL:
            return (
                f"the continuous-time problem has no solution: a joint is outside its limits at τ = {tau:g}"
            )
    return ""


def verify_point(
    instance: Instance,
    x: np.ndarray,
    working: list[RowKey] | None = None,
    certify_from: np.ndarray | None = None,
) -> Verification:
    """Rows (and an adaptive working set's), objective and (Pb) the dense check at x, and the
    continuous-time certificate when `certify_from` gives the instants to start it from. A wild x
    overflows quietly to inf/NaN margins, which the checks then find infeasible; numpy's warnings
    would only be noise."""
    x = np.asarray(x, dtype=float)
    with np.errstate(all="ignore"):
        worst, name = row_violations(instance, x)
        if working:
            extra, extra_name = working_violations(instance, x, working)
            if extra > worst:
                worst, name = extra, extra_name
        dense = dense_check(instance, x) if instance.part == "b" else None
        metrics = motion_metrics(instance, x) if instance.part == "b" else None
    certificate = (
        certify(instance, x, certify_from) if certify_from is not None and dense is not None else None
    )
    return Verification(
        objective=objective_value(instance, x),
        max_violation=worst,
        worst_row=name,
        feasible=worst <= FEAS_TOL,
        dense=dense,
        certificate=certificate,
        metrics=metrics,
    )
