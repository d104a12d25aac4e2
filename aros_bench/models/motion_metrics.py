"""How human-like one Pb motion θ(τ) is: hand-path straightness, the hand-speed profile (peak and
skew), the jerk cost of the hand path and each joint's excursion (docs/motion.md).

Everything is exact up to rounding and the quadrature:
- θ(τ) is closed form (docs/model.md §6, T = 1, t_b = 0.5 so ϑ = 1), and so are θ̇, θ̈, θ⃛;
- the hand point H = origin of DH frame 7 and its τ-derivatives up to the third come from the
  kinematics of robot/kinematics.py run on truncated Taylor series (`Jet`, Taylor-mode automatic
  differentiation: every +, ×, sin, cos carries the first three derivatives along), so no finite
  differences anywhere;
- the integrals are composite Simpson on τ_j = j/2000 (2001 points); the speed peak is the root of
  d|v|/dτ, found from a cubic Hermite fit of it (value and exact slope at both ends of the grid
  cell), error O(h⁴); joint extremes are the roots of θ̇_k, bracketed on the grid, found by Newton.
Units: mm, rad; times with T = 1 s, so τ-derivatives are per-second derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..problem.instance import Instance
from ..problem.motion import DURATION_S, bounce_exponent
from ..robot.data import Robot
from ..robot.kinematics import arm_frames

INTERVALS = 2000  # Simpson on τ_j = j/2000, j = 0 … 2000
ORDER = 3  # derivatives carried by a Jet
NEWTON_STEPS = 3  # per extremum of a joint: the secant start is within ~1e-7 of the root already
MIN_DISTANCE_MM = 1e-9  # below it the straight-line distance is zero: straightness is undefined
FACTORIALS = np.array([1.0, 1.0, 2.0, 6.0])[:, None]
MM2_PER_M2 = 1e6  # for printing a jerk cost in m²/s⁵


class Jet:
    """A truncated Taylor series f(τ + ε) = Σ_k c_k ε^k (k = 0 … 3) at many τ at once: c has shape
    (4, K), c_k = f^(k)(τ)/k!. Supports what the kinematics uses: +, −, × and sin, cos (JetOps)."""

    __slots__ = ("_sin_cos", "c")

    def __init__(self, c: np.ndarray) -> None:
        self.c = c
        self._sin_cos: tuple[Jet, Jet] | None = None

    def __add__(self, other: Jet | float) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.c + other.c)
        c = self.c.copy()
        c[0] = c[0] + other
        return Jet(c)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.c)

    def __sub__(self, other: Jet | float) -> Jet:
        return self + (-other)

    def __rsub__(self, other: float) -> Jet:
        return (-self) + other

    def __mul__(self, other: Jet | float) -> Jet:
        if not isinstance(other, Jet):
            return Jet(self.c * other)
        a, b = self.c, other.c  # the Cauchy product, truncated: c_k = Σ_{i+j=k} a_i b_j
        out = a[0] * b
        out[1:] += a[1] * b[:3]
        out[2:] += a[2] * b[:2]
        out[3] += a[3] * b[0]
        return Jet(out)

    __rmul__ = __mul__

    def sin_cos(self) -> tuple[Jet, Jet]:
        """(sin, cos) of the series: s' = c·u', c' = −s·u', coefficient by coefficient."""
        if self._sin_cos is None:
            u = self.c
            s, c = np.empty_like(u), np.empty_like(u)
            s[0], c[0] = np.sin(u[0]), np.cos(u[0])
            for k in range(1, ORDER + 1):
                s[k] = sum(j * u[j] * c[k - j] for j in range(1, k + 1)) / k
                c[k] = -sum(j * u[j] * s[k - j] for j in range(1, k + 1)) / k
            self._sin_cos = (Jet(s), Jet(c))
        return self._sin_cos

    def derivative(self, k: int) -> np.ndarray:
        """f^(k)(τ) at every τ."""
        return self.c[k] * math.factorial(k)


class JetOps:
    """The kinematics' math namespace (robot/frames.MathOps) over Jets."""

    def sin(self, x: Jet) -> Jet:
        return x.sin_cos()[0]

    def cos(self, x: Jet) -> Jet:
        return x.sin_cos()[1]

    def keep(self, kind: str, key: tuple, value: Jet) -> Jet:
        return value

    def at(self, prefix: tuple) -> JetOps:
        return self


JETS = JetOps()


# ------------------------------------------------------------------------------------- the motion law


def _check_bounce_exponent() -> None:
    if bounce_exponent() != 1.0:
        raise NotImplementedError("the closed-form derivatives assume t_b = T/2 (ϑ = 1), as the model does")


def profile_derivatives(taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(s, q) and their first three τ-derivatives, each 4 × K: s = 10τ³ − 15τ⁴ + 6τ⁵ and
    q = sin²(πτ) (ϑ = 1)."""
    _check_bounce_exponent()
    t = np.asarray(taus, dtype=float)
    s = np.array(
        [
            t**3 * (10.0 - 15.0 * t + 6.0 * t**2),
            30.0 * t**2 * (1.0 - t) ** 2,
            60.0 * t * (1.0 - t) * (1.0 - 2.0 * t),
            60.0 - 360.0 * t + 360.0 * t**2,
        ]
    )
    sin2, cos2 = np.sin(2 * np.pi * t), np.cos(2 * np.pi * t)
    q = np.array([(1.0 - cos2) / 2, np.pi * sin2, 2 * np.pi**2 * cos2, -4 * np.pi**3 * sin2])
    return s, q


def joint_derivatives(
    taus: np.ndarray, theta0: np.ndarray, theta_f: np.ndarray, theta_b: np.ndarray
) -> np.ndarray:
    """θ, θ̇, θ̈, θ⃛ (per τ) of every joint: 4 × n_joints × K (rad, rad per unit τ …)."""
    s, q = profile_derivatives(taus)
    theta0, theta_f, theta_b = (np.asarray(v, dtype=float)[:, None] for v in (theta0, theta_f, theta_b))
    out = (theta_f - theta0)[None] * s[:, None, :] + (theta_b - theta0)[None] * q[:, None, :]
    out[0] += theta0
    return out


# ------------------------------------------------------------------------------------- the hand path


@dataclass(frozen=True)
class HandPath:
    """H(τ) on the uniform grid τ_j = j/N (j = 0 … N, N even) and its exact τ-derivatives, 3 × (N + 1)
    each: position (mm), velocity (mm per unit τ), acceleration, jerk."""

    taus: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    jerk: np.ndarray


def uniform_taus(intervals: int = INTERVALS) -> np.ndarray:
    if intervals < 2 or intervals % 2:
        raise ValueError(f"Simpson's rule needs an even number of intervals ≥ 2, got {intervals}")
    return np.arange(intervals + 1) / intervals


def tool_on_last_axis(robot: Robot) -> bool:
    """The tool point lies on the last arm joint's axis: that joint turns about z, and after it
    come only fixed joints that move along z and turn about z."""
    last = max(i for i, j in enumerate(robot.joints) if j.moves)
    if robot.joints[last].kind != "revolute" or robot.joints[last].axis != (0.0, 0.0, 1.0):
        return False
    return all(j.xyz_mm[:2] == (0.0, 0.0) and j.rpy_rad[:2] == (0.0, 0.0) for j in robot.joints[last + 1 :])


def hand_path(
    robot: Robot, theta0: np.ndarray, theta_f: np.ndarray, theta_b: np.ndarray, intervals: int = INTERVALS
) -> HandPath:
    """The hand point H(τ) of the motion θ0 → θb → θf and its derivatives, by Taylor-mode AD."""
    taus = uniform_taus(intervals)
    # H, the origin of ARoS's frame 7, does not turn with θ7 (it rotates frame 7 about its own z
    # axis through H), so θ7 enters as a constant: the same point at a seventh less cost (so for
    # any tool point on the last joint's axis)
    moving = robot.n_arm - 1 if tool_on_last_axis(robot) else robot.n_arm
    arm = slice(0, moving)
    ends = [np.asarray(v, dtype=float)[arm] for v in (theta0, theta_f, theta_b)]
    theta = joint_derivatives(taus, *ends) / FACTORIALS[:, None]
    jets: list[Jet | float] = [Jet(np.ascontiguousarray(theta[:, k, :])) for k in range(moving)]
    point = arm_frames(robot, [*jets, *[0.0] * (robot.n_arm - moving)], JETS)[-1].p
    coords = [p if isinstance(p, Jet) else Jet(np.zeros((ORDER + 1, taus.size)) + p) for p in point]
    d = [np.array([c.derivative(k) for c in coords]) for k in range(ORDER + 1)]
    return HandPath(taus, d[0], d[1], d[2], d[3])


# ------------------------------------------------------------------------------------------ metrics


@dataclass(frozen=True)
class PathMetrics:
    """The hand-path metrics (docs/motion.md); None where undefined (a hand that does not move)."""

    straightness: float | None  # path length / ‖H(1) − H(0)‖ (≥ 1)
    speed_peak_tau: float | None  # τ of the largest hand speed (fraction of T)
    speed_skew: float | None  # skewness of the speed profile over τ (> 0: early peak)
    jerk_cost: float | None  # ∫₀^T ‖d³H/dt³‖² dt (mm²/s⁵)
    path_length_mm: float | None
    distance_mm: float | None  # ‖H(1) − H(0)‖
    speed_peak_mm_s: float | None  # the largest hand speed (mm/s)


@dataclass(frozen=True)
class MotionMetrics(PathMetrics):
    joint_excursion_rad: tuple[float, ...] | None = None  # max − min of each joint over [0, 1]


def simpson_weights(count: int) -> np.ndarray:
    """Composite Simpson weights for `count` (odd) equally spaced points on [0, 1]."""
    w = np.ones(count)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return w / (3.0 * (count - 1))


def _speed_slopes(path: HandPath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """|v|, d|v|/dτ and d²|v|/dτ² at the grid points (per unit τ)."""
    v, a, j = path.velocity, path.acceleration, path.jerk
    speed = np.linalg.norm(v, axis=0)
    va = np.einsum("ik,ik->k", v, a)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = np.where(speed > 0, va / speed, 0.0)
        curve = (np.einsum("ik,ik->k", a, a) + np.einsum("ik,ik->k", v, j) - slope**2) / speed
    return speed, slope, np.where(speed > 0, curve, 0.0)


def speed_peak(path: HandPath) -> tuple[float, float]:
    """(τ, |v| per unit τ) of the largest speed: the grid's largest, refined to the root of d|v|/dτ
    in the neighbouring cell by a cubic Hermite fit of d|v|/dτ (error O(h⁴))."""
    speed, slope, curve = _speed_slopes(path)
    k = int(np.argmax(speed))
    taus = path.taus
    if k == 0 or k == taus.size - 1:
        return float(taus[k]), float(speed[k])
    i = k if slope[k] > 0 else k - 1  # the cell [τ_i, τ_i+1] where d|v|/dτ changes sign
    h = float(taus[i + 1] - taus[i])
    g0, g1, d0, d1 = slope[i], slope[i + 1], curve[i] * h, curve[i + 1] * h
    cubic = [2 * g0 + d0 - 2 * g1 + d1, -3 * g0 - 2 * d0 + 3 * g1 - d1, d0, g0]  # in u = (τ − τ_i)/h
    roots = [r.real for r in np.roots(cubic) if abs(r.imag) < 1e-9 and -1e-9 <= r.real <= 1 + 1e-9]
    if not roots:
        return float(taus[k]), float(speed[k])
    u = min(roots, key=lambda r: abs(r - (k - i)))
    tau = float(taus[i] + np.clip(u, 0.0, 1.0) * h)
    return tau, peak_speed_at(path, i, tau)


def peak_speed_at(path: HandPath, i: int, tau: float) -> float:
    """|v| at τ inside cell i, from the Taylor series of v at τ_i (exact to O(h³) relative to the
    jerk; the peak value is reported, not recorded)."""
    e = tau - float(path.taus[i])
    v = path.velocity[:, i] + e * path.acceleration[:, i] + e * e / 2 * path.jerk[:, i]
    return float(np.linalg.norm(v))


def path_metrics(path: HandPath) -> PathMetrics:
    """Straightness, speed peak and skew, jerk cost of a hand path (uniform grid, exact derivatives).
    Speeds are per second and the jerk cost per s⁵ with T = DURATION_S."""
    values = (path.position, path.velocity, path.acceleration, path.jerk)
    if not all(np.all(np.isfinite(v)) for v in values):
        return PathMetrics(None, None, None, None, None, None, None)
    w = simpson_weights(path.taus.size)
    speed = np.linalg.norm(path.velocity, axis=0)
    length = float(w @ speed)
    distance = float(np.linalg.norm(path.position[:, -1] - path.position[:, 0]))
    jerk = float(w @ np.einsum("ik,ik->k", path.jerk, path.jerk)) / DURATION_S**5
    if length <= 0.0:
        return PathMetrics(None, None, None, jerk, 0.0, distance, 0.0)
    mean = float(w @ (path.taus * speed)) / length
    spread = path.taus - mean
    variance = float(w @ (spread**2 * speed)) / length
    skew = float(w @ (spread**3 * speed)) / (length * variance**1.5)
    tau, peak = speed_peak(path)
    return PathMetrics(
        straightness=length / distance if distance > MIN_DISTANCE_MM else None,
        speed_peak_tau=tau,
        speed_skew=skew,
        jerk_cost=jerk,
        path_length_mm=length,
        distance_mm=distance,
        speed_peak_mm_s=peak / DURATION_S,
    )


def joint_excursions(
    theta0: np.ndarray, theta_f: np.ndarray, theta_b: np.ndarray, intervals: int = INTERVALS
) -> np.ndarray:
    """max − min of each θ_k(τ) over [0, 1] (rad), exactly: the extremes are at τ = 0, 1 or at the
    roots of θ̇_k, bracketed by the sign changes of θ̇_k on the grid and found by Newton's method
    (closed-form θ̇, θ̈; secant start, steps kept in the cell). Two roots inside one grid cell
    (5e−4 wide) would be missed; the extreme between them then differs from the grid's values by
    about h³·max|θ⃛|/12 ≈ 1e−11·max|θ⃛| at most."""
    taus = uniform_taus(intervals)
    d = joint_derivatives(taus, theta0, theta_f, theta_b)
    low, high = d[0].min(axis=1), d[0].max(axis=1)
    joint, cell = np.nonzero(np.sign(d[1][:, :-1]) * np.sign(d[1][:, 1:]) < 0)
    if joint.size:
        a, b = taus[cell], taus[cell + 1]
        ra, rb = d[1][joint, cell], d[1][joint, cell + 1]
        tau = a - ra * (b - a) / (rb - ra)  # the secant's root
        theta0, theta_f, theta_b = (np.asarray(v, dtype=float) for v in (theta0, theta_f, theta_b))
        direct, bounce = (theta_f - theta0)[joint], (theta_b - theta0)[joint]
        for _ in range(NEWTON_STEPS):
            s, q = profile_derivatives(tau)
            step = (direct * s[1] + bounce * q[1]) / (direct * s[2] + bounce * q[2])
            tau = np.clip(tau - np.nan_to_num(step), a, b)
        s, q = profile_derivatives(tau)
        value = theta0[joint] + direct * s[0] + bounce * q[0]
        np.minimum.at(low, joint, value)
        np.maximum.at(high, joint, value)
    return high - low


def motion_metrics(instance: Instance, theta_b: np.ndarray, intervals: int = INTERVALS) -> MotionMetrics:
    """Every metric of the Pb motion θ0 → θb → θf of an instance (θ0 = the robot's home posture,
    as the dense check takes it)."""
    theta0 = instance.scene.robot.theta_home_rad
    theta_f = instance.final_posture_rad
    theta_b = np.asarray(theta_b, dtype=float)
    with np.errstate(all="ignore"):
        path = path_metrics(hand_path(instance.scene.robot, theta0, theta_f, theta_b, intervals))
        excursion = joint_excursions(theta0, theta_f, theta_b, intervals)
    spans = tuple(float(v) for v in excursion) if np.all(np.isfinite(excursion)) else None
    return MotionMetrics(**vars(path), joint_excursion_rad=spans)


# --------------------------------------------------------------------------- the minimum-jerk reference


def minimum_jerk_path(distance_mm: float, intervals: int = INTERVALS) -> HandPath:
    """A straight minimum-jerk movement of length D along x (Flash & Hogan 1985): x = D·s(τ)."""
    taus = uniform_taus(intervals)
    s, _ = profile_derivatives(taus)
    zero = np.zeros((2, taus.size))
    return HandPath(taus, *(np.vstack([distance_mm * s[k][None], zero]) for k in range(ORDER + 1)))


MINIMUM_JERK = {"straightness": 1.0, "speed_peak_tau": 0.5, "speed_skew": 0.0, "jerk_per_D2": 720.0}
# Flash & Hogan's minimum-jerk reach: straight, a symmetric bell peaking at T/2 (peak speed
# 1.875·D/T), jerk cost 720·D²/T⁵.


def minimum_jerk_note() -> str:
    """One line for tables and figures: the reference values."""
    return (
        "Minimum-jerk reference (Flash & Hogan 1985): straightness 1, speed peak at τ = 0.5, skew 0, "
        "jerk cost 720·D²/T⁵ (D = straight-line distance). Human reach-to-grasp peaks earlier, at "
        "roughly a third of the movement, with a longer deceleration (skew > 0; Jeannerod 1984)."
    )
