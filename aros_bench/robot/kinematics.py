"""Forward kinematics of the ARoS arm and Barrett hand, written once for every number type.

`theta` is a sequence of 11 joint values (rad): floats, numpy arrays (one entry per posture,
evaluated all at once), Pyomo expressions or casadi symbols. `ops` supplies sin, cos and the
naming hook (see frames.MathOps). Points are in world coordinates, mm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .data import Robot
from .frames import Frame, MathOps, Scalar, add, constant_frame, lerp, modified_dh, mul


class NumpyOps:
    """Plain numbers: floats or numpy arrays, evaluated elementwise."""

    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)

    def keep(self, kind: str, key: tuple, value: Scalar) -> Scalar:
        return value

    def at(self, prefix: tuple) -> NumpyOps:
        return self


NUMPY = NumpyOps()


@dataclass(frozen=True)
class Posture:
    """Every frame and point of one posture, world coordinates (mm)."""

    arm: tuple[Frame, ...]  # frames 0 (base) .. 7 (hand)
    fingers: tuple[dict[str, tuple], ...]  # per finger: knuckle, distal, tip points
    spheres: tuple[tuple[tuple, float], ...]  # (centre, radius mm), in the robot's order

    @property
    def hand(self) -> Frame:
        return self.arm[7]

    def point(self, name: str) -> tuple:
        index = {"shoulder": 1, "elbow": 3, "wrist": 5, "hand": 7}[name]
        return self.arm[index].p


def arm_frames(robot: Robot, theta: Sequence[Scalar], ops: MathOps = NUMPY) -> tuple[Frame, ...]:
    """World frames 0..7 of the arm (0 = base, 7 = hand frame, origin H at the palm)."""
    frame = constant_frame(robot.base_rotation, robot.base_origin_mm)
    frames = [frame]
    for i in range(7):
        link = modified_dh(ops, robot.alpha_rad[i], robot.a_mm[i], theta[i], robot.d_mm[i])
        frame = frame.compose(link).kept(ops, ("arm", i + 1))
        frames.append(frame)
    return tuple(frames)


def finger_points(
    robot: Robot, hand: Frame, theta: Sequence[Scalar], finger: int, ops: MathOps = NUMPY
) -> dict[str, tuple]:
    """Knuckle, distal and tip points of finger 1, 2 or 3 (Barrett chain from the hand frame)."""
    r = robot.finger_r[finger - 1]
    j = robot.finger_j[finger - 1]
    flex = theta[7 + finger]
    spread = add(mul(r, theta[7]), -(math.pi / 2) * j)
    base = hand.compose(modified_dh(ops, 0.0, r * robot.Aw_mm, spread, 0.0)).kept(
        ops, ("finger", finger, "base")
    )
    knuckle = base.compose(modified_dh(ops, math.pi / 2, robot.A1_mm, add(flex, robot.phi2_rad), 0.0)).kept(
        ops, ("finger", finger, "knuckle")
    )
    distal = knuckle.compose(
        modified_dh(ops, 0.0, robot.A2_mm, add(mul(robot.distal_coupling, flex), robot.phi3_rad), 0.0)
    ).kept(ops, ("finger", finger, "distal"))
    tip = distal.compose(modified_dh(ops, -math.pi / 2, robot.A3_mm, 0.0, robot.D3_mm))
    tip_point = tuple(ops.keep("frame", ("finger", finger, "tip", "xyz"[i]), tip.p[i]) for i in range(3))
    return {"knuckle": knuckle.p, "distal": distal.p, "tip": tip_point}


def posture(robot: Robot, theta: Sequence[Scalar], ops: MathOps = NUMPY) -> Posture:
    """All frames, finger points and the body spheres (centres named through ops.keep)."""
    arm = arm_frames(robot, theta, ops)
    fingers = tuple(finger_points(robot, arm[7], theta, k, ops) for k in (1, 2, 3))
    points = {"shoulder": arm[1].p, "elbow": arm[3].p, "wrist": arm[5].p, "hand": arm[7].p}
    spheres = []
    for spec in robot.arm_spheres:
        spheres.append((lerp(points[spec.point_from], points[spec.point_to], spec.at), spec.radius_mm))
    for finger in fingers:
        for spec in robot.finger_spheres:
            spheres.append((lerp(finger[spec.point_from], finger[spec.point_to], spec.at), spec.radius_mm))
    named = tuple(
        (tuple(ops.keep("sphere", (s + 1, "xyz"[i]), centre[i]) for i in range(3)), radius)
        for s, (centre, radius) in enumerate(spheres)
    )
    return Posture(arm=arm, fingers=fingers, spheres=named)


def finger_aperture_mm(robot: Robot, flex_rad: float) -> float:
    """d_FF: aperture of the hand with all fingers flexed by the same angle (docs/model.md §2)."""
    a = flex_rad + robot.phi2_rad
    b = (1 + robot.distal_coupling) * flex_rad + robot.phi2_rad + robot.phi3_rad
    return 2 * (
        robot.A1_mm + robot.A2_mm * math.cos(a) + robot.A3_mm * math.cos(b) - robot.D3_mm * math.sin(b)
    )


def fingertip_height_mm(robot: Robot, flex_rad: float) -> float:
    """d_FH: height of the fingertips above the palm at that flexion (docs/model.md §2)."""
    a = flex_rad + robot.phi2_rad
    b = (1 + robot.distal_coupling) * flex_rad + robot.phi2_rad + robot.phi3_rad
    return robot.A2_mm * math.sin(a) + robot.A3_mm * math.sin(b) + robot.D3_mm * math.cos(b)


def finger_aperture_slope(robot: Robot, flex_rad: float) -> float:
    """d(d_FF)/dθ, for Newton's method."""
    c = 1 + robot.distal_coupling
    a = flex_rad + robot.phi2_rad
    b = c * flex_rad + robot.phi2_rad + robot.phi3_rad
    return 2 * (-robot.A2_mm * math.sin(a) - c * robot.A3_mm * math.sin(b) - c * robot.D3_mm * math.cos(b))
