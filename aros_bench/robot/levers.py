"""Posture-independent bounds on how fast the body spheres can move, for the continuous-time
certificate (docs/continuous.md §2).

Every point of the robot hangs from its joint chain (the arm's joints, then for a Barrett finger
point the spread, knuckle and coupled distal rotations, for a parallel finger its slide). Rotation
i turns at ω_i = rate_i·θ̇_j about an axis through its joint frame's origin o_i, and the point's
distance from o_i is at most the sum of the lengths of the fixed translations between them (a
prismatic joint's at its longest travel), whatever the angles (ARoS's modified-DH link translates by
(a, d), of length √(a² + d²)). With L_i that bound, and slides p moving the point along their axes at
v_p = |q̇_p| (their axes turned by the rotations before them),
    |Q̇| ≤ Σ_i |ω_i| L_i + Σ_p v_p,
    |Q̈| ≤ Σ_i |ω̇_i| L_i + Σ_i |ω_i| (2 W_{<i} L_i + Σ_{k≥i} |ω_k| L_k + Σ_{p>i} v_p)
          + Σ_p (|q̈_p| + v_p W_{<p}),   W_{<i} = Σ_{k<i} |ω_k|,
and a sphere centre (1 − t)A + tB moves at most (1 − t) times A's bound plus t times B's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .data import BarrettHand, LinkSphere, ParallelHand, Robot, SphereSpec

SPREAD_AFTER, FLEX_AFTER = 0, 1  # Barrett: θ[n_arm] is the spread, θ[n_arm + k] finger k's flexion


@dataclass(frozen=True)
class Rotation:
    joint: int  # 0-based index of the joint value that drives it
    rate: float  # dω/dθ̇_joint (1 for a joint, r_k for the spread, the coupling for a distal link)
    lever_mm: float  # bound on the distance from the axis point o_i to the moving point
    sliding: bool = False  # a prismatic joint: the point moves along its axis at rate · q̇ (lever unused)


def _travel_mm(robot: Robot, joint: int) -> float:
    return max(abs(float(robot.theta_min_rad[joint])), abs(float(robot.theta_max_rad[joint])))


def _arm_chain(robot: Robot, frame: int, beyond_mm: float = 0.0) -> list[Rotation]:
    """The joints of the chain up to link `frame` (an index into robot.links) move its origin
    (plus `beyond_mm` of rigid offset). Joint i's axis passes through o_i, and the fixed
    translations of joints i+1 … frame (a prismatic one at its longest) follow it."""
    lengths = [j.offset_mm for j in robot.joints]
    moving = [sum(j.moves for j in robot.joints[:k]) for k in range(len(robot.joints))]
    for k, joint in enumerate(robot.joints):
        if joint.kind == "prismatic":
            lengths[k] += _travel_mm(robot, moving[k])
    chain = []
    for i in range(1, frame + 1):
        joint = robot.joints[i - 1]
        if joint.kind == "revolute":
            chain.append(Rotation(moving[i - 1], 1.0, sum(lengths[i:frame]) + beyond_mm))
        elif joint.kind == "prismatic":
            chain.append(Rotation(moving[i - 1], 1.0, 0.0, sliding=True))
    return chain


def finger_chain(robot: Robot, finger: int, point: str) -> list[Rotation]:
    """Rotations that move the knuckle, distal or tip point of Barrett finger 1, 2 or 3."""
    hand = robot.hand
    assert isinstance(hand, BarrettHand)
    r = hand.finger_r[finger - 1]
    tip_link = math.hypot(hand.A3_mm, hand.D3_mm)
    after_knuckle = {"knuckle": 0.0, "distal": hand.A2_mm, "tip": hand.A2_mm + tip_link}[point]
    after_base = hand.A1_mm + after_knuckle
    chain = _arm_chain(robot, len(robot.joints), abs(r) * hand.Aw_mm + after_base)
    chain.append(Rotation(robot.n_arm + SPREAD_AFTER, r, after_base))
    flex = robot.n_arm + FLEX_AFTER + finger - 1
    if point != "knuckle":
        chain.append(Rotation(flex, 1.0, after_knuckle))
    if point == "tip":
        chain.append(Rotation(flex, hand.distal_coupling, tip_link))
    return chain


def link_point_chain(robot: Robot, link: str, centre_mm: tuple[float, float, float]) -> list[Rotation]:
    """What moves a point fixed to a link (of the arm, or a parallel hand's finger)."""
    offset = math.hypot(*centre_mm)
    if link in robot.links:
        return _arm_chain(robot, robot.link_index(link), offset)
    hand = robot.hand
    assert isinstance(hand, ParallelHand)
    finger = next(f for f in hand.fingers if f.link == link)
    beyond = finger.offset_mm + _travel_mm(robot, robot.n_arm) + offset
    chain = _arm_chain(robot, robot.link_index(hand.mount), beyond)
    return [*chain, Rotation(robot.n_arm, 1.0, 0.0, sliding=True)]


def point_chain(robot: Robot, point: str, finger: int | None = None) -> list[Rotation]:
    if finger is None:
        return _arm_chain(robot, robot.link_index(robot.point_link(point)))
    return finger_chain(robot, finger, point)


@dataclass(frozen=True)
class Chain:
    """A point's rotations as arrays: driving joint, |rate| and lever (mm), in chain order."""

    joints: np.ndarray
    rates: np.ndarray
    levers: np.ndarray
    sliding: np.ndarray  # True for a prismatic joint's slide

    @classmethod
    def of(cls, rotations: list[Rotation]) -> Chain:
        return cls(
            np.array([r.joint for r in rotations], dtype=int),
            np.abs(np.array([r.rate for r in rotations], dtype=float)),
            np.array([r.lever_mm for r in rotations], dtype=float),
            np.array([r.sliding for r in rotations], dtype=bool),
        )

    def bounds(self, speed: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(|Q̇|, |Q̈|) bounds, given joint-rate bounds speed[j], accel[j] (joints × intervals)."""
        if self.sliding.any():
            return self._with_slides(speed, accel)
        omega = self.rates[:, None] * speed[self.joints]  # rotations × intervals
        omega_dot = self.rates[:, None] * accel[self.joints]
        moment = omega * self.levers[:, None]
        velocity = moment.sum(axis=0)
        tails = np.cumsum(moment[::-1], axis=0)[::-1]  # Σ_{k≥i} |ω_k| L_k
        before = np.cumsum(omega, axis=0) - omega  # Σ_{k<i} |ω_k|
        acceleration = np.sum(
            omega_dot * self.levers[:, None] + omega * (2 * before * self.levers[:, None] + tails), axis=0
        )
        return velocity, acceleration

    def _with_slides(self, speed: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        turning, sliding = ~self.sliding[:, None], self.sliding[:, None]
        rate = self.rates[:, None] * speed[self.joints]
        rate_dot = self.rates[:, None] * accel[self.joints]
        omega, slide = np.where(turning, rate, 0.0), np.where(sliding, rate, 0.0)
        moment = omega * self.levers[:, None]
        velocity = moment.sum(axis=0) + slide.sum(axis=0)
        tails = np.cumsum(moment[::-1], axis=0)[::-1]
        slides_after = np.cumsum(slide[::-1], axis=0)[::-1] - slide  # Σ_{p>i} v_p
        before = np.cumsum(omega, axis=0) - omega
        turns = np.where(turning, rate_dot, 0.0) * self.levers[:, None] + omega * (
            2 * before * self.levers[:, None] + tails + slides_after
        )
        slides = np.where(sliding, rate_dot, 0.0) + slide * before
        return velocity, np.sum(turns + slides, axis=0)


Layout = tuple[tuple[Chain, ...], tuple[tuple[int, int, float], ...]]
_LAYOUTS: dict[int, tuple[Robot, Layout]] = {}


def _layout(robot: Robot) -> Layout:
    """The robot's distinct point chains, and per sphere (its two end points' chains, where between
    them it sits); built once per robot object."""
    held = _LAYOUTS.get(id(robot))
    if held is None or held[0] is not robot:
        points: dict[tuple[str, int | None], int] = {}
        chains: list[Chain] = []
        spheres = []
        specs: list[tuple[SphereSpec, int | None]] = [(spec, None) for spec in robot.arm_spheres]
        copies = (1, 2, 3) if isinstance(robot.hand, BarrettHand) else (None,)
        specs += [(spec, k) for k in copies for spec in robot.finger_spheres]
        for spec, finger in specs:
            if isinstance(spec, LinkSphere):
                chains.append(Chain.of(link_point_chain(robot, spec.link, spec.centre_mm)))
                spheres.append((len(chains) - 1, len(chains) - 1, 0.0))
                continue
            ends = []
            for point in (spec.point_from, spec.point_to):
                if (point, finger) not in points:
                    points[(point, finger)] = len(chains)
                    chains.append(Chain.of(point_chain(robot, point, finger)))
                ends.append(points[(point, finger)])
            spheres.append((ends[0], ends[1], spec.at))
        _LAYOUTS[id(robot)] = (robot, (tuple(chains), tuple(spheres)))
    return _LAYOUTS[id(robot)][1]


def sphere_radii(robot: Robot) -> list[float]:
    """Radii (mm) in the robot's sphere order (arm, then fingers 1–3)."""
    copies = 3 if isinstance(robot.hand, BarrettHand) else 1
    return [spec.radius_mm for spec in robot.arm_spheres] + [
        spec.radius_mm for _ in range(copies) for spec in robot.finger_spheres
    ]


def sphere_motion_bounds(robot: Robot, speed: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on each sphere centre's speed and acceleration (mm per unit τ, per unit τ²), given
    bounds on |θ̇_j| and |θ̈_j| (joints × intervals); rows in the robot's sphere order (arm, then the
    fingers 1–3)."""
    speed, accel = np.atleast_2d(speed), np.atleast_2d(accel)
    chains, spheres = _layout(robot)
    moved = [chain.bounds(speed, accel) for chain in chains]
    velocity = [(1 - at) * moved[i][0] + at * moved[k][0] for i, k, at in spheres]
    acceleration = [(1 - at) * moved[i][1] + at * moved[k][1] for i, k, at in spheres]
    return np.array(velocity), np.array(acceleration)
