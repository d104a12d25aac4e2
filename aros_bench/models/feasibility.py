"""Feasibility and objective of a point, judged on the model's own rows with numpy floats:
one tolerance, one notion of a row's violation, for every check in the package."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..problem.instance import Instance
from ..robot.kinematics import NUMPY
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
    ("" when nothing is violated)."""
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
    return float(np.sum((instance.scene.robot.theta_home_rad - np.asarray(x, dtype=float)) ** 2))
