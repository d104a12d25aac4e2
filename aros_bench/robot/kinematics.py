"""Forward kinematics of a robot's joint chain and its hand, written once for every number type.

`theta` is a sequence of the robot's joint values (rad; mm for a prismatic joint; ARoS has 11):
floats, numpy arrays (one entry per posture, evaluated all at once), Pyomo expressions or casadi
symbols. `ops` supplies sin, cos and the naming hook (see frames.MathOps). Points are in world
coordinates, mm.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .barrett import finger_points
from .chain import joint_frame
from .data import BarrettHand, LinkSphere, Robot, SphereSpec
from .frames import Frame, MathOps, Scalar, constant_frame, lerp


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

    arm: tuple[Frame, ...]  # the base link's frame, then each joint's link (ARoS: 0 .. 7, the hand)
    fingers: tuple[dict[str, tuple], ...]  # Barrett: knuckle, distal, tip; parallel: the finger's origin
    spheres: tuple[tuple[tuple, float], ...]  # (centre, radius mm), in the robot's order
    links: dict[str, Frame]  # every link's frame by name, the fingers' included
    named: dict[str, str]  # shoulder, elbow, wrist, hand → link

    @property
    def hand(self) -> Frame:
        """The tool frame: the last link of the arm's chain (ARoS: frame 7, origin H at the palm)."""
        return self.arm[-1]

    def point(self, name: str) -> tuple:
        """A named point (shoulder, elbow, wrist, hand): the origin of its link's frame."""
        return self.links[self.named[name]].p


def arm_frames(robot: Robot, theta: Sequence[Scalar], ops: MathOps = NUMPY) -> tuple[Frame, ...]:
    """World frames of the base link and of every link of the arm's chain."""
    frame = constant_frame(robot.base_rotation, robot.base_origin_mm)
    frames = [frame]
    moving = 0
    for i, joint in enumerate(robot.joints):
        q = theta[moving] if joint.moves else 0.0
        moving += joint.moves
        frame = frame.compose(joint_frame(ops, joint, q)).kept(ops, ("arm", i + 1))
        frames.append(frame)
    return tuple(frames)


def _sphere_centre(spec: SphereSpec, links: dict[str, Frame], points: dict[str, tuple]) -> tuple:
    if isinstance(spec, LinkSphere):
        return links[spec.link].apply(spec.centre_mm)
    return lerp(points[spec.point_from], points[spec.point_to], spec.at)


def posture(robot: Robot, theta: Sequence[Scalar], ops: MathOps = NUMPY) -> Posture:
    """All frames, finger points and the body spheres (centres named through ops.keep)."""
    arm = arm_frames(robot, theta, ops)
    links = dict(zip(robot.links, arm, strict=True))
    first = robot.n_arm  # the hand's first joint
    centres = []
    fingers: tuple[dict[str, tuple], ...]
    if isinstance(robot.hand, BarrettHand):
        fingers = tuple(finger_points(robot.hand, arm[-1], theta, first, k, ops) for k in (1, 2, 3))
    else:
        mount = links[robot.hand.mount]
        finger_frames = [
            mount.compose(joint_frame(ops, joint, theta[first])).kept(ops, ("finger", k + 1, "base"))
            for k, joint in enumerate(robot.hand.fingers)
        ]
        links |= {joint.link: frame for joint, frame in zip(robot.hand.fingers, finger_frames, strict=True)}
        fingers = tuple({"base": frame.p} for frame in finger_frames)
    points = {name: links[link].p for name, link in robot.points}
    for spec in robot.arm_spheres:
        centres.append((_sphere_centre(spec, links, points), spec.radius_mm))
    for finger in fingers if isinstance(robot.hand, BarrettHand) else ({},):
        for spec in robot.finger_spheres:
            centres.append((_sphere_centre(spec, links, finger), spec.radius_mm))
    named = tuple(
        (tuple(ops.keep("sphere", (s + 1, "xyz"[i]), centre[i]) for i in range(3)), radius)
        for s, (centre, radius) in enumerate(centres)
    )
    return Posture(arm=arm, fingers=fingers, spheres=named, links=links, named=dict(robot.points))
