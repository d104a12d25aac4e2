"""Posture-independent bounds on how fast the body spheres can move, for the continuous-time
certificate (docs/continuous.md §2).

Every point of the robot hangs from a chain of revolute rotations (arm joints 1–7, then for a
finger point the spread, knuckle and coupled distal rotations). Rotation i turns at ω_i = rate_i·θ̇_j
about an axis through a frame origin o_i, and the point's distance from o_i is at most the sum of
the lengths of the translations between them (each modified-DH link translates by (a, d), of length
√(a² + d²), whatever the angles). With L_i that bound,
    |Q̇| ≤ Σ_i |ω_i| L_i,
    |Q̈| ≤ Σ_i |ω̇_i| L_i + Σ_i |ω_i| (2 W_{<i} L_i + Σ_{k≥i} |ω_k| L_k),  W_{<i} = Σ_{k<i} |ω_k|,
and a sphere centre (1 − t)A + tB moves at most (1 − t) times A's bound plus t times B's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .data import ARM_POINTS, N_ARM, Robot, SphereSpec

ARM_FRAME = {"shoulder": 1, "elbow": 3, "wrist": 5, "hand": 7}  # the frame whose origin each point is
SPREAD, FLEX0 = 7, 8  # 0-based joints: θ8 (spread), θ9 … θ11 (finger k's flexion is FLEX0 + k − 1)


@dataclass(frozen=True)
class Rotation:
    joint: int  # 0-based index of the joint angle that drives it
    rate: float  # dω/dθ̇_joint (1 for a joint, r_k for the spread, the coupling for a distal link)
    lever_mm: float  # bound on the distance from the axis point o_i to the moving point


def _link_lengths(robot: Robot) -> list[float]:
    return [math.hypot(robot.a_mm[i], robot.d_mm[i]) for i in range(N_ARM)]


def _arm_chain(robot: Robot, frame: int, beyond_mm: float = 0.0) -> list[Rotation]:
    """Joints 1 … frame move the origin of that frame (plus `beyond_mm` of rigid offset)."""
    lengths = _link_lengths(robot)
    return [
        Rotation(i - 1, 1.0, sum(lengths[i:frame]) + beyond_mm) for i in range(1, frame + 1)
    ]  # joint i's axis passes through o_i; links i+1 … frame follow it


def finger_chain(robot: Robot, finger: int, point: str) -> list[Rotation]:
    """Rotations that move the knuckle, distal or tip point of finger 1, 2 or 3."""
    r = robot.finger_r[finger - 1]
    tip_link = math.hypot(robot.A3_mm, robot.D3_mm)
    after_knuckle = {"knuckle": 0.0, "distal": robot.A2_mm, "tip": robot.A2_mm + tip_link}[point]
    after_base = robot.A1_mm + after_knuckle
    chain = _arm_chain(robot, 7, abs(r) * robot.Aw_mm + after_base)
    chain.append(Rotation(SPREAD, r, after_base))
    flex = FLEX0 + finger - 1
    if point != "knuckle":
        chain.append(Rotation(flex, 1.0, after_knuckle))
    if point == "tip":
        chain.append(Rotation(flex, robot.distal_coupling, tip_link))
    return chain


def point_chain(robot: Robot, point: str, finger: int | None = None) -> list[Rotation]:
    if finger is None:
        if point not in ARM_POINTS:
            raise ValueError(f"no arm point {point!r}")
        return _arm_chain(robot, ARM_FRAME[point])
    return finger_chain(robot, finger, point)


@dataclass(frozen=True)
class Chain:
    """A point's rotations as arrays: driving joint, |rate| and lever (mm), in chain order."""

    joints: np.ndarray
    rates: np.ndarray
    levers: np.ndarray

    @classmethod
    def of(cls, rotations: list[Rotation]) -> Chain:
        return cls(
            np.array([r.joint for r in rotations], dtype=int),
            np.abs(np.array([r.rate for r in rotations], dtype=float)),
            np.array([r.lever_mm for r in rotations], dtype=float),
        )

    def bounds(self, speed: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(|Q̇|, |Q̈|) bounds, given joint-rate bounds speed[j], accel[j] (11 × intervals)."""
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
        specs += [(spec, k) for k in (1, 2, 3) for spec in robot.finger_spheres]
        for spec, finger in specs:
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
    return [spec.radius_mm for spec in robot.arm_spheres] + [
        spec.radius_mm for _ in (1, 2, 3) for spec in robot.finger_spheres
    ]


def sphere_motion_bounds(robot: Robot, speed: np.ndarray, accel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Bounds on each sphere centre's speed and acceleration (mm per unit τ, per unit τ²), given
    bounds on |θ̇_j| and |θ̈_j| (11 × intervals); rows in the robot's sphere order (arm, then the
    fingers 1–3)."""
    speed, accel = np.atleast_2d(speed), np.atleast_2d(accel)
    chains, spheres = _layout(robot)
    moved = [chain.bounds(speed, accel) for chain in chains]
    velocity = [(1 - at) * moved[i][0] + at * moved[k][0] for i, k, at in spheres]
    acceleration = [(1 - at) * moved[i][1] + at * moved[k][1] for i, k, at in spheres]
    return np.array(velocity), np.array(acceleration)
