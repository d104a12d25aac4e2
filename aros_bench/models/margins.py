"""Pb's rows as functions of τ, evaluated with numpy at many instants at once: the clearance
margins (obstacles with ε_obs, the target with ε(τ) = ε0(1 − τ)) and the joint-limit slacks, and
the precise local minima of each in τ (docs/continuous.md §1).

A row is named by a `RowKey` (τ, sphere, object): `sphere` is 1 … 21 and `object` an object's name
for a clearance row; for a joint-limit row `sphere` is the joint (1 … 11) and `object` is
"joint_low" or "joint_high" (its slack θ − θmin or θmax − θ, rad, must be ≥ 0).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..problem.instance import Instance
from ..problem.motion import posture_at
from ..robot.kinematics import NUMPY, posture
from .geometry import ellipsoid_margin

JOINT_LOW, JOINT_HIGH = "joint_low", "joint_high"
REFINE_STEPS = 4  # parabolic steps from the three samples around a sampled minimum


@dataclass(frozen=True)
class RowKey:
    tau: float
    sphere: int  # 1 … 21, or the joint for a joint-limit row
    object: str  # an object's name, or JOINT_LOW / JOINT_HIGH

    @property
    def is_joint(self) -> bool:
        return self.object in (JOINT_LOW, JOINT_HIGH)

    def to_json(self) -> list:
        return [self.tau, self.sphere, self.object]

    def to_dict(self) -> dict:
        """As a record's `dense_where` and `certified_where`: {tau, sphere, object}."""
        return {"tau": float(self.tau), "sphere": int(self.sphere), "object": str(self.object)}


def object_names(instance: Instance) -> list[str]:
    """Obstacles in the scene's order, then the target (the order of Pb's rows)."""
    return [*(obj.name for obj in instance.scene.obstacles), instance.scene.target.name]


def theta_at(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
    """θ(τ), 11 × len(τ) (rad)."""
    theta0 = instance.scene.robot.theta_home_rad
    values = posture_at(taus, theta0, instance.final_posture_rad, np.asarray(theta_b, dtype=float))
    return np.array([np.broadcast_to(v, taus.shape) for v in values], dtype=float)


def clearances_mm(instance: Instance, taus: np.ndarray) -> np.ndarray:
    """Each object's clearance at each τ: ε_obs for obstacles, ε0(1 − τ) for the target
    (objects × len(τ))."""
    scene = instance.scene
    rows = [np.full(taus.shape, scene.obstacle_clearance_mm) for _ in scene.obstacles]
    rows.append(scene.target_clearance0_mm * (1.0 - taus))
    return np.array(rows)


def margins_at(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
    """The clearance rows Σ(...)² at each τ with the model's clearances: objects × spheres × len(τ)."""
    taus = np.asarray(taus, dtype=float)
    body = posture(instance.scene.robot, list(theta_at(instance, taus, theta_b)), NUMPY)
    eps = clearances_mm(instance, taus)
    objects = [*instance.scene.obstacles, instance.scene.target]
    return np.array(
        [
            [np.broadcast_to(ellipsoid_margin(c, r, obj, eps[o]), taus.shape) for c, r in body.spheres]
            for o, obj in enumerate(objects)
        ]
    )


def joint_slacks(instance: Instance, theta: np.ndarray) -> np.ndarray:
    """θ − θmin and θmax − θ of the limited joints (2 × 10 × len(τ), rad), given θ (11 × len(τ))."""
    robot = instance.scene.robot
    rows = [j - 1 for j in instance.limited_joints]
    return np.array(
        [theta[rows] - robot.theta_min_rad[rows, None], robot.theta_max_rad[rows, None] - theta[rows]]
    )


def row_values(instance: Instance, keys: list[RowKey], theta_b: np.ndarray) -> np.ndarray:
    """The value of each keyed row at its own τ (margin, or joint slack in rad)."""
    if not keys:
        return np.zeros(0)
    taus = np.array([k.tau for k in keys])
    names = object_names(instance)
    values = np.empty(len(keys))
    margins = margins_at(instance, taus, theta_b)
    theta = theta_at(instance, taus, theta_b)
    robot = instance.scene.robot
    for i, key in enumerate(keys):
        if key.object == JOINT_LOW:
            values[i] = theta[key.sphere - 1, i] - robot.theta_min_rad[key.sphere - 1]
        elif key.object == JOINT_HIGH:
            values[i] = robot.theta_max_rad[key.sphere - 1] - theta[key.sphere - 1, i]
        else:
            values[i] = margins[names.index(key.object), key.sphere - 1, i]
    return values


Evaluate = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]  # τ ↦ (margins, joint slacks)


def numpy_rows(instance: Instance, theta_b: np.ndarray) -> Evaluate:
    """Pb's rows at θb as functions of τ, by the numpy kinematics."""

    def evaluate(taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return margins_at(instance, taus, theta_b), joint_slacks(instance, theta_at(instance, taus, theta_b))

    return evaluate


def _pair_values(evaluate: Evaluate, taus: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """Values of many rows, row r at taus[r]: rows[r] = (kind, i, j), kind 0 for margin[i, j], 1 for
    joint slack[i, j] (the arrays' own indices)."""
    margins, slacks = evaluate(taus)
    k = np.arange(taus.size)
    return np.where(
        rows[:, 0] == 0,
        margins[rows[:, 1] % margins.shape[0], rows[:, 2] % margins.shape[1], k],
        slacks[rows[:, 1] % 2, rows[:, 2] % slacks.shape[1], k],
    )


def _sampled(margins: np.ndarray, slacks: np.ndarray, rows: np.ndarray, at: np.ndarray) -> np.ndarray:
    """The sampled values of the rows (kind, i, j) at sample positions `at`."""
    margin = margins[rows[:, 1] % margins.shape[0], rows[:, 2] % margins.shape[1], at]
    return np.where(rows[:, 0] == 0, margin, slacks[rows[:, 1] % 2, rows[:, 2] % slacks.shape[1], at])


def local_minima(
    instance: Instance,
    evaluate: Evaluate,
    taus: np.ndarray,
    below_margin: float,
    below_slack_rad: float,
    sampled: tuple[np.ndarray, np.ndarray] | None = None,
) -> list[tuple[RowKey, float]]:
    """Every local minimum in τ of every row that is below the given level on the sample `taus`
    (sorted, inside [0, 1]), refined by parabolic interpolation between its neighbours: (row, its value).
    `sampled`: evaluate(taus) when the caller already has it."""
    margins, slacks = evaluate(taus) if sampled is None else sampled
    candidates = []  # (kind, i, j, sample index)
    for kind, rows_at, level in ((0, margins, below_margin), (1, slacks, below_slack_rad)):
        inner = rows_at[..., 1:-1]
        is_min = (inner <= rows_at[..., :-2]) & (inner <= rows_at[..., 2:]) & (inner < level)
        for i, j, t in zip(*np.nonzero(is_min), strict=True):
            candidates.append((kind, int(i), int(j), int(t) + 1))
    if not candidates:
        return []
    rows = np.array([c[:3] for c in candidates])
    at = np.array([c[3] for c in candidates])
    around = np.vstack([taus[at - 1], taus[at], taus[at + 1]])
    values = np.vstack([_sampled(margins, slacks, rows, at + d) for d in (-1, 0, 1)])
    best_tau, best = _parabolic(evaluate, rows, around, values)
    names = object_names(instance)
    found = []
    for (kind, i, j, _), tau, value in zip(candidates, best_tau, best, strict=True):
        if kind == 0:
            key = RowKey(float(tau), j + 1, names[i])
        else:
            key = RowKey(float(tau), instance.limited_joints[j], JOINT_LOW if i == 0 else JOINT_HIGH)
        found.append((key, float(value)))
    return found


def _parabolic(
    evaluate: Evaluate, rows: np.ndarray, taus: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Successive parabolic interpolation of every row at once, from its three samples around the
    minimum (taus, values: 3 × rows, the middle one lowest): the best τ seen and its value. On a
    bracket of 2e-3 a smooth row's vertex is within 1e-9 in τ after REFINE_STEPS steps."""
    t, f = taus.copy(), values.copy()
    for _ in range(REFINE_STEPS):
        a, b, c = t
        fa, fb, fc = f
        top = (b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)
        bottom = (b - a) * (fb - fc) - (b - c) * (fb - fa)
        with np.errstate(all="ignore"):
            vertex = b - 0.5 * top / bottom
        # a flat or degenerate parabola, or a vertex outside the bracket: halve the wider side
        wide = np.where(b - a > c - b, (a + b) / 2, (b + c) / 2)
        inside = np.isfinite(vertex) & (vertex > a) & (vertex < c) & (np.abs(vertex - b) > 1e-15)
        vertex = np.where(inside, vertex, wide)
        fv = _pair_values(evaluate, vertex, rows)
        # keep the bracket around the lowest of the four points
        left = vertex < b
        better = fv < fb
        a, b, c, fa, fb, fc = (
            np.where(better, np.where(left, a, b), np.where(left, vertex, a)),
            np.where(better, vertex, b),
            np.where(better, np.where(left, b, c), np.where(left, c, vertex)),
            np.where(better, np.where(left, fa, fb), np.where(left, fv, fa)),
            np.where(better, fv, fb),
            np.where(better, np.where(left, fb, fc), np.where(left, fc, fv)),
        )
        t, f = np.vstack([a, b, c]), np.vstack([fa, fb, fc])
    k = np.arange(rows.shape[0])
    pick = np.argmin(f, axis=0)
    return t[pick, k], f[pick, k]
