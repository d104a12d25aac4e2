"""What a robot is, as numbers (mm and rad): a joint chain from the base to the tool, a hand of
one kind, body spheres, and per-joint limits and home. robot/robot_file.py reads it from TOML."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .frames import const_cos, const_sin, snap

N_ARM = 7  # ARoS's arm joints (the paper's model)
N_JOINTS = 11  # ARoS's joints: 7 arm + the Barrett hand's spread and three flexions
ARM_POINTS = ("shoulder", "elbow", "wrist", "hand")
FINGER_POINTS = ("knuckle", "distal", "tip")
JOINT_KINDS = ("revolute", "prismatic", "fixed")


def rpy_rotation(rpy_rad: tuple[float, float, float]) -> tuple[tuple[float, float, float], ...]:
    """Rows of Rz(yaw) Ry(pitch) Rx(roll) (URDF's convention), entries snapped to exact 0 and ±1."""
    cr, sr = const_cos(rpy_rad[0]), const_sin(rpy_rad[0])
    cp, sp = const_cos(rpy_rad[1]), const_sin(rpy_rad[1])
    cy, sy = const_cos(rpy_rad[2]), const_sin(rpy_rad[2])
    rows = (
        (cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr),
        (sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr),
        (-sp, cp * sr, cp * cr),
    )
    return tuple((snap(a) + 0.0, snap(b) + 0.0, snap(c) + 0.0) for a, b, c in rows)  # + 0.0: no −0.0


@dataclass(frozen=True)
class Joint:
    """One joint: the fixed transform from its parent link's frame (translate by xyz_mm, then turn
    by `rotation`, rows of Rz Ry Rx of rpy_rad), then a turn about `axis` (revolute, rad) or a
    move along it (prismatic, mm), or nothing (fixed). The result is the frame of `link`."""

    name: str
    link: str
    kind: str
    xyz_mm: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]
    rotation: tuple[tuple[float, float, float], ...]
    axis: tuple[float, float, float]

    @property
    def moves(self) -> bool:
        return self.kind != "fixed"

    @property
    def offset_mm(self) -> float:
        """Length of the fixed translation (the lever it adds to every rotation before it)."""
        return math.hypot(*self.xyz_mm)

    @property
    def offset_l1_mm(self) -> float:
        """|x| + |y| + |z| of the fixed translation: a bound on its length that keeps ARoS's
        modified-DH reach (|a| + |d| per link) as it was."""
        return abs(self.xyz_mm[0]) + abs(self.xyz_mm[1]) + abs(self.xyz_mm[2])


def dh_joint(index: int, alpha_rad: float, a_mm: float, d_mm: float) -> Joint:
    """Modified (Craig) DH link i, RotX(alpha) TransX(a) RotZ(theta) TransZ(d), as a joint: RotZ and
    TransZ commute, so it is the fixed transform (a, −sin α d, cos α d), RotX(alpha), then RotZ(theta)."""
    ca, sa = const_cos(alpha_rad), const_sin(alpha_rad)
    return Joint(
        name=f"joint{index}",
        link=f"link{index}",
        kind="revolute",
        xyz_mm=(a_mm, -sa * d_mm, ca * d_mm),
        rpy_rad=(alpha_rad, 0.0, 0.0),
        rotation=((1.0, 0.0, 0.0), (0.0, ca, -sa), (0.0, sa, ca)),
        axis=(0.0, 0.0, 1.0),
    )


@dataclass(frozen=True)
class SegmentSphere:
    """A body sphere at point_from + at * (point_to - point_from), radius in mm; the points are
    named frame origins (ARoS's way of writing them, kept so that its expressions stay as they were)."""

    point_from: str
    point_to: str
    at: float
    radius_mm: float


@dataclass(frozen=True)
class LinkSphere:
    """A body sphere fixed to a link: its centre in the link's frame (mm) and its radius (mm)."""

    link: str
    centre_mm: tuple[float, float, float]
    radius_mm: float


SphereSpec = SegmentSphere | LinkSphere


@dataclass(frozen=True)
class BarrettHand:
    """The Barrett BH8-262 (docs/model.md §2): joints spread, flexion of F1, F2, F3."""

    Aw_mm: float
    A1_mm: float
    A2_mm: float
    A3_mm: float
    D3_mm: float
    phi2_rad: float
    phi3_rad: float
    distal_coupling: float
    finger_r: tuple[float, float, float]
    finger_j: tuple[float, float, float]
    kind: str = "barrett"
    n_joints: int = 4

    @property
    def extent_mm(self) -> float:
        """Every finger point lies within this distance of the hand frame's origin."""
        return abs(self.Aw_mm) + abs(self.A1_mm) + abs(self.A2_mm) + abs(self.A3_mm) + abs(self.D3_mm)


@dataclass(frozen=True)
class ParallelHand:
    """Two (or more) prismatic fingers on the link `mount`, all moved by one joint: each finger's
    travel s (mm) along its axis. `opening_mm(s)` is the gap the fingers' frames open (2 s for two
    fingers that meet at s = 0)."""

    mount: str
    fingers: tuple[Joint, ...]
    travel_max_mm: float
    kind: str = "parallel"
    n_joints: int = 1

    @property
    def extent_mm(self) -> float:
        """Every finger frame's origin lies within this distance of the mount's origin."""
        return max(f.offset_l1_mm for f in self.fingers) + abs(self.travel_max_mm)

    def opening_mm(self, travel_mm: float) -> float:
        return len(self.fingers) * travel_mm


Hand = BarrettHand | ParallelHand


@dataclass(frozen=True)
class Robot:
    """A robot. `joints` is the arm's chain, base link → tool link, fixed joints included; the
    posture θ lists the moving arm joints in chain order, then the hand's joints (rad, or mm for a
    prismatic one). The tool frame (`Posture.hand`) is the last link's."""

    name: str
    base_origin_mm: tuple[float, float, float]
    base_rotation: tuple[tuple[float, float, float], ...]  # rows of R_world<-base
    base_link: str
    joints: tuple[Joint, ...]
    theta_min_rad: np.ndarray
    theta_max_rad: np.ndarray
    theta_home_rad: np.ndarray
    hand: Hand
    arm_spheres: tuple[SphereSpec, ...]
    finger_spheres: tuple[SphereSpec, ...]  # Barrett: one finger's, repeated for F1–F3
    points: tuple[tuple[str, str], ...]  # named points (shoulder, elbow, wrist, hand) → link
    source: Path
    sha256: str
    provenance: tuple[tuple[str, str], ...] = ()
    static_spheres: tuple[LinkSphere, ...] = ()  # no joint moves them: not in the model

    @property
    def moving(self) -> tuple[Joint, ...]:
        return tuple(j for j in self.joints if j.moves)

    @property
    def n_arm(self) -> int:
        return len(self.moving)

    @property
    def n_joints(self) -> int:
        return self.n_arm + self.hand.n_joints

    @property
    def tool_link(self) -> str:
        return self.joints[-1].link

    @property
    def links(self) -> tuple[str, ...]:
        """The arm's link names, base first; index i is the frame after joint i."""
        return (self.base_link, *(j.link for j in self.joints))

    def link_index(self, link: str) -> int:
        return self.links.index(link)

    def point_link(self, name: str) -> str:
        return dict(self.points)[name]

    @property
    def prismatic(self) -> np.ndarray:
        """Per posture entry: True where the joint slides (its value in mm, not rad)."""
        arm = [j.kind == "prismatic" for j in self.moving]
        return np.array(arm + [isinstance(self.hand, ParallelHand)] * self.hand.n_joints, dtype=bool)

    @property
    def objective_weights(self) -> np.ndarray:
        """λ_k of Σ λ_k (θ0,k − θk)²: 1 (the paper's), and for a slide 1e−6, its travel counted in
        metres: a fixed finger term of (29 mm)² would otherwise swamp the arm's rad²."""
        return np.where(self.prismatic, 1e-6, 1.0)

    def from_degrees(self, values: object) -> np.ndarray:
        """A posture as files write it (deg; mm for a sliding joint) in rad (mm)."""
        given = np.asarray(values, dtype=float)
        return np.where(self.prismatic, given, np.radians(given))

    def to_degrees(self, theta: object) -> np.ndarray:
        given = np.asarray(theta, dtype=float)
        return np.where(self.prismatic, given, np.degrees(given))

    @property
    def n_spheres(self) -> int:
        copies = 3 if isinstance(self.hand, BarrettHand) else 1
        return len(self.arm_spheres) + copies * len(self.finger_spheres)

    @property
    def reach_mm(self) -> float:
        """Length of the stretched arm: Σ |x| + |y| + |z| of the fixed translations (d3 + d5 + d7
        for ARoS)."""
        return float(sum(j.offset_l1_mm for j in self.joints))

    @property
    def shoulder_mm(self) -> np.ndarray:
        """Shoulder S = origin of the shoulder point's link frame, in world coordinates."""
        R = np.array(self.base_rotation)
        position = np.zeros(3)
        rotation = np.eye(3)
        for joint in self.joints[: self.link_index(self.point_link("shoulder"))]:
            position = position + rotation @ np.array(joint.xyz_mm)
            rotation = rotation @ np.array(joint.rotation)  # θ = 0: the origin does not depend on it
        return np.array(self.base_origin_mm) + R @ position
