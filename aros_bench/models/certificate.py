"""A proof, not a sample: every row of Pb — clearance margins with the model's clearances (ε_obs;
ε(τ) = ε0(1 − τ) for the target) and the joint limits — holds on all of [0, 1] (docs/continuous.md §2).

On an interval [a, b] of width w, a C² function with |f''| ≤ M2 lies above its chord minus
M2 (τ − a)(b − τ)/2, so min f ≥ min(f(a), f(b)) − M2 w²/8. The margins' M2 comes from closed-form
bounds on |θ̇|, |θ̈| of the motion law on the interval, the kinematic chain's lever arms
(robot/levers.py) and the ellipsoid margin's derivatives; the joint slacks' from |θ̈| alone.
Intervals whose bound falls short are halved, only where needed, until every bound holds (certified),
a point is found where a row itself is violated (not certified: a counterexample), or the budget
runs out (not certified: undecided).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..problem.instance import Instance
from ..problem.motion import BOUNCE_TIME, bounce_exponent
from ..robot.kinematics import NUMPY, posture
from ..robot.levers import sphere_motion_bounds, sphere_radii
from .margins import JOINT_HIGH, JOINT_LOW, RowKey, joint_slacks, object_names, theta_at

CERTIFY_TOL = 1e-6  # a row holds when margin ≥ 1 − this, a joint slack ≥ −this·max(1, |bound|)
INITIAL_INTERVALS = 256
SPLIT = 4  # an interval not yet proven is cut into this many
STATIC_ROW = "theta_b"  # the `object` of a counterexample among the rows that do not depend on τ
MAX_POINTS = 400_000  # instants evaluated before the verdict is "undecided"
MIN_WIDTH = 1e-10
S_DDOT_MAX = 10.0 / math.sqrt(3.0)  # max |s̈| of 10τ³ − 15τ⁴ + 6τ⁵, at τ = (3 ± √3)/6


@dataclass(frozen=True)
class Certificate:
    certified: bool
    min_margin: float  # proven lower bound of every margin when certified, else the worst value found
    where: RowKey  # the row and τ of that value (the lowest bound's interval midpoint when certified)
    joint_slack_rad: float  # proven lower bound of the scaled joint slacks (or the worst found)
    points: int  # instants evaluated
    reason: str  # "" when certified


def _profile_bounds(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, ...]:
    """max |ṡ|, |s̈|, |q̇|, |q̈| on each [a, b] for s = 10τ³ − 15τ⁴ + 6τ⁵ and q = sin²(πτ)."""

    def inside(points: tuple[float, ...]) -> np.ndarray:
        return np.any([(a <= p) & (p <= b) for p in points], axis=0)

    s_dot = 30 * np.clip(0.5, a, b) ** 2 * (1 - np.clip(0.5, a, b)) ** 2  # unimodal, peak at ½
    s_ddot = lambda t: np.abs(60 * t * (1 - t) * (1 - 2 * t))  # noqa: E731
    s_ddot_max = np.where(
        inside(((3 - 3**0.5) / 6, (3 + 3**0.5) / 6)), S_DDOT_MAX, np.maximum(s_ddot(a), s_ddot(b))
    )
    q_dot = lambda t: np.pi * np.abs(np.sin(2 * np.pi * t))  # noqa: E731
    q_dot_max = np.where(inside((0.25, 0.75)), np.pi, np.maximum(q_dot(a), q_dot(b)))
    q_ddot = lambda t: 2 * np.pi**2 * np.abs(np.cos(2 * np.pi * t))  # noqa: E731
    q_ddot_max = np.where(inside((0.0, 0.5, 1.0)), 2 * np.pi**2, np.maximum(q_ddot(a), q_ddot(b)))
    return s_dot, s_ddot_max, q_dot_max, q_ddot_max


def joint_rate_bounds(
    instance: Instance, theta_b: np.ndarray, a: np.ndarray, b: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on |θ̇_j| and |θ̈_j| (per unit τ, 11 × intervals) on each [a, b]."""
    theta0 = instance.scene.robot.theta_home_rad
    direct = np.abs(instance.final_posture_rad - theta0)[:, None]
    bounce = np.abs(np.asarray(theta_b, dtype=float) - theta0)[:, None]
    s_dot, s_ddot, q_dot, q_ddot = _profile_bounds(a, b)
    return direct * s_dot + bounce * q_dot, direct * s_ddot + bounce * q_ddot


@dataclass
class _Samples:
    """Row values at sorted instants: margins (objects × spheres × K), projections N = u_k·(p − c)
    (objects × spheres × 3 × K), scaled joint slacks (2 × 10 × K)."""

    taus: np.ndarray
    margins: np.ndarray
    along: np.ndarray
    slacks: np.ndarray

    @classmethod
    def at(cls, instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> _Samples:
        scene = instance.scene
        theta = theta_at(instance, taus, theta_b)
        body = posture(scene.robot, list(theta), NUMPY)
        centres = np.array([[np.broadcast_to(v, taus.shape) for v in c] for c, _ in body.spheres])  # S×3×K
        radii = np.array([r for _, r in body.spheres])
        objects = [*scene.obstacles, scene.target]
        along = np.array(
            [
                np.einsum(
                    "ia,sit->sat",
                    np.asarray(obj.rotation, dtype=float),
                    centres - np.asarray(obj.position_mm)[None, :, None],
                )
                for obj in objects
            ]
        )  # O × S × 3 × K
        eps = np.array([np.full(taus.shape, scene.obstacle_clearance_mm) for _ in scene.obstacles])
        eps = np.vstack([eps.reshape(-1, taus.size), scene.target_clearance0_mm * (1 - taus)[None]])
        half = np.array([obj.half_size_mm for obj in objects])  # O × 3
        scale = half[:, None, :, None] + radii[None, :, None, None] + eps[:, None, None, :]
        margins = np.sum((along / scale) ** 2, axis=2)
        bounds = _limit_scale(instance)
        return cls(taus, margins, along, joint_slacks(instance, theta) / bounds[..., None])

    def take(self, index: np.ndarray) -> _Samples:
        """The samples at these positions (along the last axis)."""
        return _Samples(
            self.taus[index], self.margins[..., index], self.along[..., index], self.slacks[..., index]
        )

    @staticmethod
    def join(parts: list[_Samples]) -> _Samples:
        cat = lambda key: np.concatenate([getattr(p, key) for p in parts], axis=-1)  # noqa: E731
        return _Samples(cat("taus"), cat("margins"), cat("along"), cat("slacks"))


def _limit_scale(instance: Instance) -> np.ndarray:
    robot = instance.scene.robot
    rows = [j - 1 for j in instance.limited_joints]
    return np.array(
        [
            np.maximum(1.0, np.abs(robot.theta_min_rad[rows])),
            np.maximum(1.0, np.abs(robot.theta_max_rad[rows])),
        ]
    )


def _interval_bounds(
    instance: Instance, theta_b: np.ndarray, left: _Samples, right: _Samples
) -> tuple[np.ndarray, np.ndarray]:
    """Proven lower bounds on each interval [left.taus[i], right.taus[i]]: margins (O × S × I) and
    scaled joint slacks (2 × 10 × I)."""
    scene = instance.scene
    a, b = left.taus, right.taus
    width = b - a
    speed, accel = joint_rate_bounds(instance, theta_b, a, b)
    velocity, acceleration = sphere_motion_bounds(scene.robot, speed, accel)  # S × I
    objects = [*scene.obstacles, scene.target]
    radii = np.array([r for r in sphere_radii(scene.robot)])
    half = np.array([obj.half_size_mm for obj in objects])  # O × 3
    shrink = np.array([0.0] * len(scene.obstacles) + [scene.target_clearance0_mm])  # −dε/dτ
    eps_low = np.vstack(
        [
            np.full((len(scene.obstacles), a.size), scene.obstacle_clearance_mm),
            scene.target_clearance0_mm * (1 - b)[None],
        ]
    )  # O × I
    scale = half[:, None, :, None] + radii[None, :, None, None] + eps_low[:, None, None, :]  # O × S × 3 × I
    n_max = (np.abs(left.along) + np.abs(right.along) + velocity[None, :, None, :] * width) / 2
    e = shrink[:, None, None, None]
    a_max = n_max / scale
    a1_max = (velocity[None, :, None, :] + a_max * e) / scale
    a2_max = (acceleration[None, :, None, :] + 2 * e * a1_max) / scale
    curvature = 2 * np.sum(a1_max**2 + a_max * a2_max, axis=2)  # O × S × I
    margin_low = np.minimum(left.margins, right.margins) - curvature * width**2 / 8
    rows = [j - 1 for j in instance.limited_joints]
    joint_curvature = accel[rows][None] / _limit_scale(instance)[..., None]
    slack_low = np.minimum(left.slacks, right.slacks) - joint_curvature * width**2 / 8
    return margin_low, slack_low


def _key(instance: Instance, index: tuple, tau: float, joint: bool) -> RowKey:
    if joint:
        side, j = index
        return RowKey(tau, instance.limited_joints[j], JOINT_LOW if side == 0 else JOINT_HIGH)
    o, s = index
    return RowKey(tau, int(s) + 1, object_names(instance)[o])


def certify(instance: Instance, theta_b: np.ndarray, hints: np.ndarray | None = None) -> Certificate:
    """Prove (or refute) that every row of Pb holds on [0, 1] at θb; `hints` are instants worth
    sampling from the start (a solve's grid and working set). Only the intervals not yet proven
    are carried from one pass to the next; each is cut into SPLIT parts."""
    if not math.isclose(bounce_exponent(BOUNCE_TIME), 1.0):
        raise ValueError("the certificate's profile bounds assume t_b = T/2 (ϑ = 1)")
    theta_b = np.asarray(theta_b, dtype=float)
    static = _static_rows(instance, theta_b)
    if static is not None:
        return static
    taus = np.linspace(0.0, 1.0, INITIAL_INTERVALS + 1)
    if hints is not None and len(hints):
        taus = np.unique(np.concatenate([taus, np.clip(np.asarray(hints, dtype=float), 0.0, 1.0)]))
    with np.errstate(all="ignore"):
        samples = _Samples.at(instance, taus, theta_b)
        points = taus.size
        worst = _worst_sample(instance, samples, points)
        if worst is not None:
            return worst
        left, right = samples.take(np.arange(taus.size - 1)), samples.take(np.arange(1, taus.size))
        proven = (np.inf, None, np.inf)  # lowest bound so far: (margin, where, joint slack)
        while True:
            margin_low, slack_low = _interval_bounds(instance, theta_b, left, right)
            # written so that a bound that is not a number is never taken as proven
            short = ~np.all(margin_low >= 1 - CERTIFY_TOL, axis=(0, 1)) | ~np.all(
                slack_low >= -CERTIFY_TOL, axis=(0, 1)
            )
            done = ~short
            if done.any():
                proven = _lowest(instance, left, right, margin_low, slack_low, done, proven)
            if not short.any():
                assert proven[1] is not None  # some interval was proven
                return Certificate(True, proven[0], proven[1], proven[2], points, "")
            left, right = left.take(np.flatnonzero(short)), right.take(np.flatnonzero(short))
            width = right.taus - left.taus
            if points + (SPLIT - 1) * width.size > MAX_POINTS or width.min() < MIN_WIDTH * SPLIT:
                low = _lowest(
                    instance, left, right, margin_low[..., short], slack_low[..., short], None, proven
                )
                return _undecided(low, points)
            inner = (left.taus[:, None] + width[:, None] * np.arange(1, SPLIT)[None] / SPLIT).ravel()
            fresh = _Samples.at(instance, inner, theta_b)
            points += inner.size
            worst = _worst_sample(instance, fresh, points)
            if worst is not None:
                return worst
            cut = [
                fresh.take(np.arange(k, inner.size, SPLIT - 1)) for k in range(SPLIT - 1)
            ]  # k-th inner point
            left, right = _Samples.join([left, *cut]), _Samples.join([*cut, right])


def _worst_sample(instance: Instance, samples: _Samples, points: int) -> Certificate | None:
    """A counterexample: an instant where a row itself is violated (or not a number)."""
    margins = np.where(np.isfinite(samples.margins), samples.margins, -np.inf)
    slacks = np.where(np.isfinite(samples.slacks), samples.slacks, -np.inf)
    if margins.min() >= 1 - CERTIFY_TOL and slacks.min() >= -CERTIFY_TOL:
        return None
    o, s, k = np.unravel_index(int(np.argmin(margins)), margins.shape)
    side, j, kj = np.unravel_index(int(np.argmin(slacks)), slacks.shape)
    if margins.min() < 1 - CERTIFY_TOL:
        where = _key(instance, (o, s), float(samples.taus[k]), False)
        why = f"sphere {where.sphere} is within the clearance of {where.object} at τ = {where.tau:.6f}"
    else:
        where = _key(instance, (side, j), float(samples.taus[kj]), True)
        why = f"joint {where.sphere} passes its limit at τ = {where.tau:.6f}"
    why = f"violated: {why} (margin {margins.min():.6g}, joint slack {slacks.min():.3g})"
    return Certificate(False, float(margins.min()), where, float(slacks.min()), points, why)


def _lowest(instance, left, right, margin_low, slack_low, among, proven):
    """The lowest bounds over the intervals `among` (all when None), against `proven` so far:
    (margin, where, joint slack); `where` is the margin's row, or the joint's when only a joint
    slack falls short."""
    if among is not None:
        margin_low, slack_low = margin_low[..., among], slack_low[..., among]
        left, right = left.take(np.flatnonzero(among)), right.take(np.flatnonzero(among))
    o, s, i = np.unravel_index(int(np.argmin(margin_low)), margin_low.shape)
    low, slack = float(margin_low.min()), min(float(slack_low.min()), proven[2])
    if low >= 1 - CERTIFY_TOL and float(slack_low.min()) < -CERTIFY_TOL:
        side, j, k = np.unravel_index(int(np.argmin(slack_low)), slack_low.shape)
        tau = float((left.taus[k] + right.taus[k]) / 2)
        return min(low, proven[0]), _key(instance, (side, j), tau, True), slack
    if low >= proven[0]:
        return proven[0], proven[1], slack
    tau = float((left.taus[i] + right.taus[i]) / 2)
    return low, _key(instance, (o, s), tau, False), slack


def _static_rows(instance: Instance, theta_b: np.ndarray) -> Certificate | None:
    """Pb's rows that do not depend on τ — θb9 − θb10 = 0, the bounds of θb, θb8 fixed — as a
    counterexample when one is broken beyond CERTIFY_TOL (scaled as the records scale them)."""
    robot = instance.scene.robot
    limited = [j - 1 for j in instance.limited_joints]
    checks = [(f"θb{j} − θb{k} = 0", j, abs(theta_b[j - 1] - theta_b[k - 1])) for j, k in instance.coupled]
    for j, value in instance.fixed.items():
        checks.append((f"θb{j} fixed at {value:g}", j, abs(theta_b[j - 1] - value) / max(1.0, abs(value))))
    for j in limited:
        low, high = robot.theta_min_rad[j], robot.theta_max_rad[j]
        checks.append((f"θb{j + 1} ≥ its lower limit", j + 1, (low - theta_b[j]) / max(1.0, abs(low))))
        checks.append((f"θb{j + 1} ≤ its upper limit", j + 1, (theta_b[j] - high) / max(1.0, abs(high))))
    name, joint, excess = max(checks, key=lambda item: -np.inf if np.isnan(item[2]) else item[2])
    if not np.all(np.isfinite(theta_b)):
        name, joint, excess = "θb is not finite", 0, np.inf
    if excess <= CERTIFY_TOL:
        return None
    where = RowKey(0.0, joint, STATIC_ROW)  # τ plays no part: a row of θb itself
    return Certificate(False, float("nan"), where, -float(excess), 0, f"violated: {name} (by {excess:.3g})")


def _undecided(low: tuple, points: int) -> Certificate:
    margin, where, slack = low
    why = (
        f"undecided: no violation found at {points} instants, but the bound near "
        f"τ = {where.tau:.6f} ({where.object}, sphere {where.sphere}) stays at {margin:.6g}"
    )
    return Certificate(False, margin, where, slack, points, why)
