"""The Barrett hand's fingers (docs/model.md §2): their chain from the hand frame, over any number
type, and the aperture and fingertip height of a symmetric grasp."""

from __future__ import annotations

import math
from collections.abc import Sequence

from .data import BarrettHand, Robot
from .frames import Frame, MathOps, Scalar, add, modified_dh, mul


def barrett(robot: Robot) -> BarrettHand:
    if not isinstance(robot.hand, BarrettHand):
        raise ValueError(f"robot {robot.name!r} has a {robot.hand.kind} hand, not a Barrett hand")
    return robot.hand


def finger_points(
    hand_data: BarrettHand, hand: Frame, theta: Sequence[Scalar], first: int, finger: int, ops: MathOps
) -> dict[str, tuple]:
    """Knuckle, distal and tip points of finger 1, 2 or 3; theta[first] is the spread and
    theta[first + k] finger k's flexion (rad)."""
    r = hand_data.finger_r[finger - 1]
    j = hand_data.finger_j[finger - 1]
    flex = theta[first + finger]
    spread = add(mul(r, theta[first]), -(math.pi / 2) * j)
    base = hand.compose(modified_dh(ops, 0.0, r * hand_data.Aw_mm, spread, 0.0)).kept(
        ops, ("finger", finger, "base")
    )
    knuckle = base.compose(
        modified_dh(ops, math.pi / 2, hand_data.A1_mm, add(flex, hand_data.phi2_rad), 0.0)
    ).kept(ops, ("finger", finger, "knuckle"))
    distal = knuckle.compose(
        modified_dh(
            ops, 0.0, hand_data.A2_mm, add(mul(hand_data.distal_coupling, flex), hand_data.phi3_rad), 0.0
        )
    ).kept(ops, ("finger", finger, "distal"))
    tip = distal.compose(modified_dh(ops, -math.pi / 2, hand_data.A3_mm, 0.0, hand_data.D3_mm))
    tip_point = tuple(ops.keep("frame", ("finger", finger, "tip", "xyz"[i]), tip.p[i]) for i in range(3))
    return {"knuckle": knuckle.p, "distal": distal.p, "tip": tip_point}


def finger_aperture_mm(robot: Robot, flex_rad: float) -> float:
    """d_FF: aperture of the hand with all fingers flexed by the same angle (docs/model.md §2)."""
    h = barrett(robot)
    a = flex_rad + h.phi2_rad
    b = (1 + h.distal_coupling) * flex_rad + h.phi2_rad + h.phi3_rad
    return 2 * (h.A1_mm + h.A2_mm * math.cos(a) + h.A3_mm * math.cos(b) - h.D3_mm * math.sin(b))


def fingertip_height_mm(robot: Robot, flex_rad: float) -> float:
    """d_FH: height of the fingertips above the palm at that flexion (docs/model.md §2)."""
    h = barrett(robot)
    a = flex_rad + h.phi2_rad
    b = (1 + h.distal_coupling) * flex_rad + h.phi2_rad + h.phi3_rad
    return h.A2_mm * math.sin(a) + h.A3_mm * math.sin(b) + h.D3_mm * math.cos(b)


def finger_aperture_slope(robot: Robot, flex_rad: float) -> float:
    """d(d_FF)/dθ, for Newton's method."""
    h = barrett(robot)
    c = 1 + h.distal_coupling
    a = flex_rad + h.phi2_rad
    b = c * flex_rad + h.phi2_rad + h.phi3_rad
    return 2 * (-h.A2_mm * math.sin(a) - c * h.A3_mm * math.sin(b) - c * h.D3_mm * math.cos(b))
