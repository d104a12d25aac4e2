"""One Pb motion θ(τ) in numbers, for the figures: computed with the numpy kinematics (never the
compiled NLP): θ(τ) from the motion law of docs/model.md §6 with the instance's θ0 and θf and the given θb,
the hand path H(τ) and the body spheres from `posture`, the collision marks from the dense check of
docs/model.md §11 (τ = j/1000 plus the grid points, clearance 0, the target included; judge/independent.py),
and the motion metrics of docs/motion.md (models/motion_metrics.py), marked on the hand-speed figure."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..judge.independent import (
    COLLISION_TOL,
    DenseCheck,
    clearance_margins,
    dense_check,
    dense_taus,
    posture_at_many,
)
from ..models.motion_metrics import MM2_PER_M2, MotionMetrics, motion_metrics
from ..problem.instance import Instance
from ..problem.motion import DURATION_S
from ..robot.kinematics import NUMPY, Posture, posture

SPEED_STEP = 1e-5  # τ step of the central differences


@dataclass(frozen=True)
class Motion:
    """One Pb motion sampled on the dense grid (τ = 0, j/1000, the grid points, 1)."""

    taus: np.ndarray  # K
    theta: np.ndarray  # 11 × K, rad
    hand: np.ndarray  # 3 × K, mm
    speed: np.ndarray  # K, mm/s (T = 1 s)
    direct_speed: np.ndarray  # K, mm/s of the direct movement alone (θb = θ0)
    grid_taus: np.ndarray  # the interior grid points τ_i, i = 1 … N_T − 1
    grid_hand: np.ndarray  # 3 × (N_T − 1)
    clash: np.ndarray  # K booleans: some sphere inside some object (clearance 0)
    dense: DenseCheck
    metrics: MotionMetrics | None = None  # docs/motion.md


def check_instance(instance: Instance, theta_b: np.ndarray) -> np.ndarray:
    if instance.part != "b" or instance.theta_f_rad is None or instance.grid is None:
        raise ValueError(f"{instance.name}: motion figures need a Pb instance (θf and a time grid)")
    theta_b = np.asarray(theta_b, dtype=float)
    n = instance.scene.robot.n_joints
    if theta_b.shape != (n,):
        raise ValueError(f"θb must hold {n} joint values, got shape {theta_b.shape}")
    return theta_b


def postures(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> tuple[np.ndarray, Posture]:
    """θ(τ) (11 × K) and the posture at every τ at once (numpy kinematics)."""
    theta = np.array(posture_at_many(instance, np.asarray(taus, dtype=float), theta_b))
    return theta, posture(instance.scene.robot, list(theta), NUMPY)


def hand_points(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
    """H(τ), 3 × K mm."""
    _, body = postures(instance, taus, theta_b)
    return np.array([np.broadcast_to(v, np.shape(taus)) for v in body.hand.p], dtype=float)


def hand_speed(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> np.ndarray:
    """|dH/dt| in mm/s (T = 1 s): central differences in τ, one-sided at τ = 0 and 1."""
    taus = np.asarray(taus, dtype=float)
    low = np.clip(taus - SPEED_STEP, 0.0, 1.0)
    high = np.clip(taus + SPEED_STEP, 0.0, 1.0)
    step = hand_points(instance, high, theta_b) - hand_points(instance, low, theta_b)
    return np.linalg.norm(step, axis=0) / (high - low) / DURATION_S


def clash_mask(instance: Instance, body: Posture, count: int) -> np.ndarray:
    """At each sampled τ: is some body sphere inside some object (margin < 1, clearance 0)?"""
    _, margins = clearance_margins(instance, body, count)
    return np.asarray((margins < 1.0 - COLLISION_TOL).any(axis=(0, 1)))


def motion(instance: Instance, theta_b: np.ndarray) -> Motion:
    theta_b = check_instance(instance, theta_b)
    taus = np.unique(np.concatenate([[0.0], dense_taus(instance), [1.0]]))
    theta, body = postures(instance, taus, theta_b)
    hand = np.array([np.broadcast_to(v, taus.shape) for v in body.hand.p], dtype=float)
    grid_taus = instance.bounce_grid.interior_taus
    return Motion(
        taus=taus,
        theta=theta,
        hand=hand,
        speed=hand_speed(instance, taus, theta_b),
        direct_speed=hand_speed(instance, taus, instance.scene.robot.theta_home_rad),
        grid_taus=grid_taus,
        grid_hand=hand_points(instance, grid_taus, theta_b),
        clash=clash_mask(instance, body, taus.size),
        dense=dense_check(instance, theta_b),
        metrics=motion_metrics(instance, theta_b),
    )


def intervals(taus: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """Maximal runs of True in mask as (τ_first, τ_last)."""
    runs, start = [], None
    for k, flag in enumerate(mask):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            runs.append((float(taus[start]), float(taus[k - 1])))
            start = None
    if start is not None:
        runs.append((float(taus[start]), float(taus[-1])))
    return runs


def title(instance: Instance, label: str) -> str:
    grid = instance.bounce_grid
    return f"{instance.name}, Δ = {grid.dt:g} (N_T = {grid.n_steps}) — {label}"


def dense_summary(dense: DenseCheck) -> str:
    where = dense.where or {}
    spot = f"τ = {where.get('tau', math.nan):.3f}, sphere {where.get('sphere')} vs {where.get('object')}"
    if dense.collision_free:
        return f"collision-free on the dense check (smallest margin {dense.min_margin:.3f} at {spot})"
    return f"COLLIDES between grid points: smallest margin {dense.min_margin:.3f} at {spot}"


def metrics_lines(metrics: MotionMetrics) -> list[str]:
    """The motion metrics beside the minimum-jerk reference (Flash & Hogan 1985), for a figure."""

    def number(value: float | None, digits: int) -> str:
        return "–" if value is None else f"{value:.{digits}f}".replace("-", "−")

    jerk = None if metrics.jerk_cost is None else metrics.jerk_cost / MM2_PER_M2
    reference = None if metrics.distance_mm is None else 720.0 * metrics.distance_mm**2 / MM2_PER_M2
    return [
        f"straightness {number(metrics.straightness, 3)}  (minimum jerk: 1)",
        f"speed peak at τ = {number(metrics.speed_peak_tau, 3)} (0.5), "
        f"skew {number(metrics.speed_skew, 3)} (0)",
        f"jerk cost {number(jerk, 1)} m²/s⁵  (720·D²/T⁵ = {number(reference, 1)})",
    ]


def mark_metrics(ax, metrics: MotionMetrics | None) -> None:
    """On a hand-speed plot: a line at the speed peak and the metrics in a box on the side away
    from the peak."""
    if metrics is None or metrics.speed_peak_tau is None:
        return
    peak = metrics.speed_peak_tau
    ax.axvline(peak, color="#2ca02c", ls="--", lw=1.0, label=f"speed peak, τ = {peak:.3f}")
    right = peak < 0.5
    ax.text(
        0.985 if right else 0.015,
        0.975,
        "\n".join(metrics_lines(metrics)),
        transform=ax.transAxes,
        ha="right" if right else "left",
        va="top",
        multialignment="left",
        fontsize=7.5,
        bbox={"facecolor": "white", "edgecolor": "0.8", "alpha": 0.85, "boxstyle": "round,pad=0.3"},
    )
