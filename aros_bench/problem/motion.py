"""The motion law θ(τ) of the paper's eq. (1) and the time grid (docs/model.md §6)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import UserError
from ..robot.frames import Scalar, add, mul

DURATION_S = 1.0  # T
BOUNCE_TIME = 0.5  # t_b, as a fraction of T
N_T_MAX = 2000


def bounce_exponent(t_b: float = BOUNCE_TIME) -> float:
    """ϑ = −ln 2 / ln t_b (1 for t_b = 0.5)."""
    return -math.log(2.0) / math.log(t_b)


def direct_profile(tau: float | np.ndarray) -> float | np.ndarray:
    """10τ³ − 15τ⁴ + 6τ⁵: the bell-shaped (minimum-jerk) position profile."""
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


def bounce_profile(tau: float | np.ndarray) -> float | np.ndarray:
    """sin²(π τ^ϑ): out to the bounce posture at t_b and back."""
    value = np.sin(np.pi * np.power(tau, bounce_exponent())) ** 2
    return float(value) if np.ndim(value) == 0 else value


def joint_at(tau: float | np.ndarray, theta0: float, theta_f: Scalar, theta_b: Scalar) -> Scalar:
    """One joint at τ (v0 = a0 = 0): θ0 + (θf − θ0) s(τ) + (θb − θ0) q(τ)."""
    return joint_from_profiles(direct_profile(tau), bounce_profile(tau), theta0, theta_f, theta_b)


def joint_from_profiles(s: Scalar, q: Scalar, theta0: Scalar, theta_f: Scalar, theta_b: Scalar) -> Scalar:
    """θ0 + (θf − θ0) s + (θb − θ0) q, given the profiles' values s(τ), q(τ) at one instant."""
    return add(theta0, mul(s, add(theta_f, -theta0)), mul(q, add(theta_b, -theta0)))


def posture_at(
    tau: float | np.ndarray,
    theta0: Sequence[float] | np.ndarray,
    theta_f: Sequence[Scalar] | np.ndarray,
    theta_b: Sequence[Scalar] | np.ndarray,
) -> list[Scalar]:
    """All joints at τ (rad); τ may be an array of instants, giving one array per joint."""
    return [joint_at(tau, a, f, b) for a, f, b in zip(theta0, theta_f, theta_b, strict=True)]


@dataclass(frozen=True)
class TimeGrid:
    dt: float  # Δ in units of T
    n_steps: int  # N_T

    @property
    def interior(self) -> list[int]:
        """Indices i = 1 … N_T − 1 where Pb's rows are imposed."""
        return list(range(1, self.n_steps))

    def tau(self, i: int) -> float:
        return i / self.n_steps

    @property
    def interior_taus(self) -> np.ndarray:
        """τ_i of the interior points, in order."""
        return np.array([self.tau(i) for i in self.interior], dtype=float)


def time_grid(dt: float) -> TimeGrid:
    """Validate Δ: it must divide T into 2 … 2000 equal steps (within 1e−9 relative)."""
    if not isinstance(dt, int | float) or isinstance(dt, bool) or not math.isfinite(dt) or dt <= 0:
        raise UserError(f"--dt must be a positive number, got {dt!r}")
    ratio = DURATION_S / dt
    if not math.isfinite(ratio):
        raise UserError(f"--dt {dt:g} gives N_T beyond {N_T_MAX}; it must lie in 2 … {N_T_MAX}")
    n = round(ratio)
    if n < 1 or abs(ratio - n) > 1e-9 * ratio:
        raise UserError(f"--dt {dt:g} does not divide T = {DURATION_S:g} into equal steps")
    if not 2 <= n <= N_T_MAX:
        raise UserError(f"--dt {dt:g} gives N_T = {n}; it must lie in 2 … {N_T_MAX}")
    return TimeGrid(dt=float(dt), n_steps=n)
