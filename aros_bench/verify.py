"""Independent judgement of a solver's answer: every model row recomputed with the numpy
kinematics (not the compiled NLP), the dense continuous-time check of Pb (MODEL.md §9), and the
status order and classes of HARNESS.md."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .models.instance import Instance
from .models.rows import model_rows, violation
from .motion import posture_at
from .robot.kinematics import NUMPY, posture
from .solvers.base import CONVERGED, INFEASIBLE, ITERATION_LIMIT, TIME_LIMIT
from .task import ellipsoid_margin

FEAS_TOL = 1e-6
COLLISION_TOL = 1e-6
DENSE_POINTS = 1000

STATUSES = (
    "not_installed",
    "skipped",
    "error",
    "time_limit",
    "local_infeasibility",
    "optimal",
    "infeasible_point",
    "feasible",
    "iteration_limit",
    "failed",
)
CLASS_OF = {
    "optimal": "solved",
    "feasible": "feasible",
    **{
        s: "failed"
        for s in (
            "time_limit",
            "local_infeasibility",
            "infeasible_point",
            "iteration_limit",
            "failed",
            "error",
        )
    },
    "not_installed": "absent",
    "skipped": "absent",
}
CLASS_RANK = {"solved": 0, "feasible": 1, "failed": 2, "absent": 3}  # best first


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


def objective_value(instance: Instance, x: np.ndarray) -> float:
    """Σ λ_k (θ0,k − x_k)², λ = 1, over all 11 joints (fixed finger terms included)."""
    return float(np.sum((instance.scene.robot.theta_home_rad - x) ** 2))


def row_violations(instance: Instance, x: np.ndarray) -> tuple[float, str]:
    """Largest scaled violation over every model row, and that row's name."""
    worst, name = 0.0, ""
    for row in model_rows(instance, list(x), NUMPY):
        excess = violation(float(row.body), row.lower, row.upper)
        if excess > worst:
            worst = excess
            name = f"{row.block}[{','.join(str(i) for i in row.index)}]" if row.index else row.block
    for joint, value in instance.fixed.items():
        excess = abs(x[joint - 1] - value) / max(1.0, abs(value))
        if excess > worst:
            worst, name = excess, f"fixed theta{joint}"
    return worst, name


def dense_taus(instance: Instance) -> np.ndarray:
    grid = np.arange(1, DENSE_POINTS) / DENSE_POINTS
    points = np.array([instance.grid.tau(i) for i in instance.grid.interior])
    return np.unique(np.concatenate([grid, points]))


def dense_check(instance: Instance, theta_b: np.ndarray) -> DenseCheck:
    """Margins on τ = j/1000 and the grid points, clearance 0, target included; joint excess
    over all 11 joints."""
    robot = instance.scene.robot
    taus = dense_taus(instance)
    theta = np.array(posture_at_many(instance, taus, theta_b))  # 11 × K
    body = posture(robot, list(theta), NUMPY)
    objects = [*instance.scene.obstacles, instance.scene.target]
    best = (np.inf, None)
    for obj in objects:
        for s, (centre, radius) in enumerate(body.spheres, start=1):
            margin = np.broadcast_to(ellipsoid_margin(centre, radius, obj, 0.0), taus.shape)
            k = int(np.argmin(margin))
            if margin[k] < best[0]:
                best = (float(margin[k]), {"tau": float(taus[k]), "sphere": s, "object": obj.name})
    low = robot.theta_min_rad[:, None] - theta
    high = theta - robot.theta_max_rad[:, None]
    excess = float(max(0.0, low.max(), high.max()))
    return DenseCheck(
        min_margin=best[0],
        where=best[1],
        joint_excess_rad=excess,
        collision_free=best[0] >= 1.0 - COLLISION_TOL,
    )


def posture_at_many(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> list[np.ndarray]:
    """θ(τ) for many τ at once: one array per joint."""
    theta0 = instance.scene.robot.theta_home_rad
    return [
        np.broadcast_to(value, taus.shape)
        for value in posture_at(taus, theta0, instance.theta_f_rad, theta_b)
    ]


def verify_point(instance: Instance, x: np.ndarray) -> Verification:
    x = np.asarray(x, dtype=float)
    worst, name = row_violations(instance, x)
    dense = dense_check(instance, x) if instance.part == "b" else None
    return Verification(
        objective=objective_value(instance, x),
        max_violation=worst,
        worst_row=name,
        feasible=worst <= FEAS_TOL,
        dense=dense,
    )


def classify(claim: str | None, feasible: bool | None) -> str:
    """HARNESS.md's status from what the solver claimed and what we found; first match wins.
    (not_installed, skipped and error are decided before there is a claim.)"""
    if claim == TIME_LIMIT:
        return "time_limit"
    if claim == INFEASIBLE:
        return "local_infeasibility"
    if claim == CONVERGED:
        return "optimal" if feasible else "infeasible_point"
    if feasible:
        return "feasible"
    if claim == ITERATION_LIMIT:
        return "iteration_limit"
    return "failed"
