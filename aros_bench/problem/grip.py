"""Grip geometry (docs/model.md §5): finger flexion θ*, aperture d_obj and palm distance d_HO; for
a parallel hand the fingers' travel s* instead of θ*, the tool point at the target (d_HO = 0)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import UserError
from ..robot.barrett import finger_aperture_mm, finger_aperture_slope, fingertip_height_mm
from ..robot.data import ParallelHand
from .scene import Scene

TIP_SPHERE_MM = 5.0
PRECISION_MARGIN_MM = 10.0
FULL_CLOSURE_FACTOR = 1.2
NEWTON_START_DEG = 60.0


@dataclass(frozen=True)
class Grip:
    radius_mm: float  # r = min(s_x, s_y)
    aperture_mm: float  # d_obj
    theta_star_rad: float  # θ*: d_FF(θ*) = d_obj (rad); a parallel hand's travel s* (mm)
    palm_distance_mm: float  # d_HO


def solve_flexion(scene: Scene, aperture_mm: float) -> float:
    """θ* with d_FF(θ*) = aperture, by Newton from 60°; UserError if the object does not fit."""
    robot = scene.robot
    theta = math.radians(NEWTON_START_DEG)
    for _ in range(100):
        residual = finger_aperture_mm(robot, theta) - aperture_mm
        slope = finger_aperture_slope(robot, theta)
        if slope == 0:
            break
        step = residual / slope
        theta -= step
        if abs(step) < 1e-14 and abs(residual) < 1e-9:
            break
    converged = abs(finger_aperture_mm(robot, theta) - aperture_mm) < 1e-8
    low, high = robot.theta_min_rad[8], robot.theta_max_rad[8]
    if not converged or not low <= theta <= high:
        raise UserError(
            f"{scene.shown}: target.half_size: the object does not fit the hand (aperture "
            f"{aperture_mm:.1f} mm needs a finger flexion outside "
            f"[{math.degrees(low):.0f}°, {math.degrees(high):.0f}°])"
        )
    return theta


def parallel_grip(scene: Scene, hand: ParallelHand) -> Grip:
    """The opening is the object's width across the fingers, 2r, plus the target's clearance ε0;
    each finger travels s* = opening / (number of fingers); the tool point sits at the target."""
    r = min(scene.target.half_size_mm[:2])
    opening = 2 * r + scene.target_clearance0_mm
    travel = opening / len(hand.fingers)
    joint = scene.robot.n_joints - 1
    low, high = scene.robot.theta_min_rad[joint], scene.robot.theta_max_rad[joint]
    if not low <= travel <= high:
        raise UserError(
            f"{scene.shown}: target.half_size: the object does not fit the hand (an opening of "
            f"{opening:.1f} mm needs a finger travel of {travel:.1f} mm, outside [{low:g}, {high:g}] mm)"
        )
    return Grip(radius_mm=r, aperture_mm=opening, theta_star_rad=travel, palm_distance_mm=0.0)


def grip_geometry(scene: Scene) -> Grip:
    if isinstance(scene.robot.hand, ParallelHand):
        return parallel_grip(scene, scene.robot.hand)
    sx, sy, sz = scene.target.half_size_mm
    r = min(sx, sy)
    if scene.closure == "full":
        aperture = FULL_CLOSURE_FACTOR * 2 * r
        theta = solve_flexion(scene, aperture)
        palm = r if scene.grip_type == "side" else sz
    else:
        aperture = 2 * r + 2 * TIP_SPHERE_MM + PRECISION_MARGIN_MM
        theta = solve_flexion(scene, aperture)
        palm = fingertip_height_mm(scene.robot, theta)
    return Grip(radius_mm=r, aperture_mm=aperture, theta_star_rad=theta, palm_distance_mm=palm)
