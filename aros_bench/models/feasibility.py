"""Feasibility and objective of a point, judged on the model's own rows with numpy floats:
one tolerance, one notion of a row's violation, for every check in the package."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..problem.instance import Instance
from ..robot.kinematics import NUMPY
from .margins import margins_at, object_names, theta_at
from .rows import model_rows

FEAS_TOL = 1e-6  # a point is feasible when its largest scaled violation is at most this


def violation(value: float, lower: float | None, upper: float | None) -> float:
    """Excess of a row over its bound, divided by max(1, |bound|) (docs/harness.md); a row that does
    not evaluate to a finite number is violated without bound."""
    if not math.isfinite(value):
        return math.inf
    worst = 0.0
    if lower is not None and value < lower:
        worst = max(worst, (lower - value) / max(1.0, abs(lower)))
    if upper is not None and value > upper:
        worst = max(worst, (value - upper) / max(1.0, abs(upper)))
    return worst


def row_label(block: str, index: tuple) -> str:
    return f"{block}[{','.join(str(i) for i in index)}]" if index else block


def row_violations(instance: Instance, x: Sequence[float] | np.ndarray) -> tuple[float, str]:
    """Largest scaled violation over every model row and every fixed joint, and that row's name
    ("" when nothing is violated). Pb's rows are evaluated for all instants at once."""
    if instance.part == "b":
        return bounce_violations(instance, np.asarray(x, dtype=float))
    return _each_row(instance, x)


def _each_row(instance: Instance, x: Sequence[float] | np.ndarray) -> tuple[float, str]:
    """row_violations row by row, from models/rows.py's rows (any part)."""
    worst, name = 0.0, ""
    for row in model_rows(instance, list(x), NUMPY):
        excess = violation(float(row.body), row.lower, row.upper)
        if excess > worst:
            worst, name = excess, row_label(row.block, row.index)
    for joint, value in instance.fixed.items():
        excess = abs(x[joint - 1] - value) / max(1.0, abs(value))
        if excess > worst:
            worst, name = excess, f"fixed theta{joint}"
    return worst, name


def objective_value(instance: Instance, x: Sequence[float] | np.ndarray) -> float:
    """Σ λ_k (θ0,k − x_k)², λ = 1, over all 11 joints (fixed finger terms included)."""
    robot = instance.scene.robot
    squares = (robot.theta_home_rad - np.asarray(x, dtype=float)) ** 2
    weights = robot.objective_weights
    return float(np.sum(squares if np.all(weights == 1.0) else weights * squares))


def _scaled(values: np.ndarray, lower: np.ndarray | None, upper: np.ndarray | None) -> np.ndarray:
    """`violation` for arrays of values and bounds (broadcast); not a number counts as infinite."""
    worst = np.zeros(np.shape(values))
    if lower is not None:
        worst = np.maximum(worst, (lower - values) / np.maximum(1.0, np.abs(lower)))
    if upper is not None:
        worst = np.maximum(worst, (values - upper) / np.maximum(1.0, np.abs(upper)))
    return np.where(np.isfinite(values), worst, np.inf)


def bounce_violations(instance: Instance, x: np.ndarray) -> tuple[float, str]:
    """Pb's row_violations with every instant at once: the same rows, in the same order (so the
    first worst row wins as it does row by row), the same scaling and names."""
    grid = instance.bounce_grid
    steps = np.array(grid.interior)
    taus = grid.interior_taus
    robot = instance.scene.robot
    limited = [j - 1 for j in instance.limited_joints]
    with np.errstate(all="ignore"):
        theta = theta_at(instance, taus, x)[limited]  # joints × instants
        low = _scaled(theta.T, robot.theta_min_rad[limited], None)  # instants × joints
        high = _scaled(theta.T, None, robot.theta_max_rad[limited])
        margins = margins_at(instance, taus, x)  # objects × spheres × instants
        clear = _scaled(np.moveaxis(margins, -1, 0), np.ones(1), None)  # instants × objects × spheres
        coupled = instance.coupled
        coupling = _scaled(np.array([x[j - 1] - x[k - 1] for j, k in coupled]), np.zeros(1), np.zeros(1))
        bounds = np.stack(
            [
                _scaled(x[limited], robot.theta_min_rad[limited], None),
                _scaled(x[limited], None, robot.theta_max_rad[limited]),
            ],
            axis=1,
        ).ravel()  # the bounds of θb, low then high per joint
        tail = [coupling, bounds]
    blocks = [np.stack([low, high], axis=2).ravel(), clear.ravel(), *tail]
    flat = np.concatenate(blocks)
    fixed = [(j, abs(x[j - 1] - v) / max(1.0, abs(v))) for j, v in instance.fixed.items()]
    k = int(np.argmax(flat))
    worst = float(flat[k])
    best_fixed = max(fixed, key=lambda item: item[1], default=(0, 0.0))
    if best_fixed[1] > worst:
        return float(best_fixed[1]), f"fixed theta{best_fixed[0]}"
    if worst <= 0.0:
        return 0.0, ""
    names = object_names(instance)
    n_limits, n_clear = low.size * 2, clear.size
    if k < n_limits:
        t, j, side = np.unravel_index(k, (taus.size, len(limited), 2))
        return worst, row_label(
            "joint_limit", (int(steps[t]), instance.limited_joints[j], ("low", "high")[side])
        )
    if k < n_limits + n_clear:
        t, o, s = np.unravel_index(k - n_limits, clear.shape)
        return worst, row_label("obstacle", (int(steps[t]), names[o], int(s) + 1))
    if k < n_limits + n_clear + len(coupled):
        return worst, "finger_coupling"
    j, side = np.unravel_index(k - n_limits - n_clear - len(coupled), (len(limited), 2))
    return worst, row_label("bounce_limit", (instance.limited_joints[j], ("low", "high")[side]))
