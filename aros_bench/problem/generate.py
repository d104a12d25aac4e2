"""Random scenes in the packaged scene schema (docs/harness.md, "Generated scenes"): the pure
drawing of one candidate from a numpy Generator, its geometric checks and its TOML text. Nothing
here solves; sweep/suite.py keeps or rejects candidates with the reference Pa solve.

All lengths mm, angles deg (as in scene files). The world: table top at z = 1000 mm, the robot's
front towards −x, the right shoulder at about (2, 390, 1502) mm; P1–P4's targets sit at
x ≈ −600…−560, y ≈ 420…500 mm and their obstacles 120–250 mm from the target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..robot.data import Robot

ROBOT = "aros"
OBSTACLE_CLEARANCE_MM = 5.0  # ε_obs, as P1–P4
TARGET_CLEARANCE0_MM = 10.0  # ε0, as P1–P4


@dataclass(frozen=True)
class Workspace:
    """Where a robot's scenes are drawn, uniform over each range (mm, deg; every value rounded to
    1 mm or 1°): the table, the targets, their sizes, and the obstacles' bearing from the target
    (from world +x: the robot's side of the target and beside it)."""

    robot: str
    prefix: str  # of the scene names: S000 (ARoS), panda-S000
    table_z_mm: float  # table top (not modelled)
    target_x_mm: tuple[float, float]
    target_y_mm: tuple[float, float]
    column_radius_mm: tuple[float, float]  # side grip: an upright column, half-sizes (r, r, h)
    column_half_height_mm: tuple[float, float]
    disc_radius_mm: tuple[float, float]  # above grip, full closure: a disc, half-sizes (r, r, t)
    disc_half_thickness_mm: tuple[float, float]
    wheel_radius_mm: tuple[float, float]  # above grip, precision: a wheel lying flat (r, r, t)
    wheel_half_thickness_mm: tuple[float, float]
    obstacle_bearing_deg: tuple[float, float]
    precision: bool = True  # does the hand have a precision closure (a parallel hand: no)


# ARoS: table top at z = 1000 mm, the robot's front towards −x, the right shoulder at about (2, 390,
# 1502) mm; P1–P4's targets sit at x ≈ −600…−560, y ≈ 420…500 mm, their obstacles' bearings −108°
# … 106°. Above grip, full closure: the palm rests on the top face (d_HO = t), where F3's knuckle
# sphere (25 mm, 50 mm from the palm centre) clears a disc only when r ≤ 26 mm or so, so a small
# thick disc.
AROS = Workspace(
    robot="aros",
    prefix="S",
    table_z_mm=1000.0,
    target_x_mm=(-720.0, -480.0),
    target_y_mm=(280.0, 680.0),
    column_radius_mm=(20.0, 35.0),
    column_half_height_mm=(50.0, 100.0),
    disc_radius_mm=(18.0, 26.0),
    disc_half_thickness_mm=(10.0, 20.0),
    wheel_radius_mm=(35.0, 60.0),
    wheel_half_thickness_mm=(8.0, 16.0),
    obstacle_bearing_deg=(-120.0, 120.0),
)
# The Panda: its base on the table (z = 0), facing +x, as problems/panda/P1–P4. A column ≤ 18 mm in
# radius (the palm's capsule, 73 mm behind the tool point, must clear it at the grasp), a disc
# 15–30 mm (an opening 2r + ε0 within the fingers' 80 mm); obstacles on the robot's side (−x).
PANDA = Workspace(
    robot="panda",
    prefix="panda-S",
    table_z_mm=0.0,
    target_x_mm=(380.0, 620.0),
    target_y_mm=(-250.0, 250.0),
    column_radius_mm=(10.0, 18.0),
    column_half_height_mm=(50.0, 100.0),
    disc_radius_mm=(15.0, 30.0),
    disc_half_thickness_mm=(8.0, 15.0),
    wheel_radius_mm=(15.0, 30.0),
    wheel_half_thickness_mm=(8.0, 15.0),
    obstacle_bearing_deg=(60.0, 300.0),
    precision=False,
)
WORKSPACES = {w.robot: w for w in (AROS, PANDA)}
WHEEL_SUPPORT_MM = 8.0  # the wheel rests on a support this far above the table, mm
OBSTACLE_COUNT_WEIGHTS = (0.1, 0.35, 0.35, 0.2)  # P(0), P(1), P(2), P(3 obstacles)
OBSTACLE_DISTANCE_MM = (120.0, 280.0)  # horizontal, obstacle centre to target centre
OBSTACLE_HALF_WIDTH_MM = (30.0, 50.0)  # each of the box's x and y half-sizes
OBSTACLE_HALF_HEIGHT_MM = (40.0, 80.0)
OBSTACLE_ROLL_DEG = (0.0, 90.0)  # turn of the upright box about the vertical axis

COMFORT = 0.85  # the target centre stays within this share of the arm's reach d3 + d5 + d7
GAP_MM = 10.0  # least horizontal gap between the footprints of two objects
COUNT_WORDS = ("no obstacle", "one obstacle", "two obstacles", "three obstacles")

# reasons a candidate fails its geometric checks
TOO_FAR = "target beyond comfortable reach"
OVERLAP = "objects overlap"


@dataclass(frozen=True)
class Box:
    """An upright object: centre (mm), turn about the vertical (deg), half-sizes (mm)."""

    name: str
    position_mm: tuple[float, float, float]
    roll_deg: float
    half_size_mm: tuple[float, float, float]

    @property
    def footprint_mm(self) -> float:
        """Radius of a circle round its horizontal footprint: the box's corners (mm)."""
        return math.hypot(self.half_size_mm[0], self.half_size_mm[1])


@dataclass(frozen=True)
class Candidate:
    """One drawn scene, before any solve."""

    seed: int
    index: int  # the candidate's place in the seed's sequence, from 0
    grip_type: str  # side (column) | above (wheel)
    closure: str  # full | precision
    target: Box
    obstacles: tuple[Box, ...]
    robot: str = ROBOT

    @property
    def summary(self) -> str:
        closure = f"{self.closure} closure"
        return f"{self.target.name}, {self.grip_type} grip, {closure}, {COUNT_WORDS[len(self.obstacles)]}"


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    """One draw, rounded to a whole mm or degree (a clean number in the file; -0.0 made 0.0)."""
    return float(round(rng.uniform(*bounds))) + 0.0


def _target(rng: np.random.Generator, grip_type: str, closure: str, ws: Workspace) -> Box:
    x, y = _uniform(rng, ws.target_x_mm), _uniform(rng, ws.target_y_mm)
    table = ws.table_z_mm
    if grip_type == "side":
        r, h = _uniform(rng, ws.column_radius_mm), _uniform(rng, ws.column_half_height_mm)
        return Box("column", (x, y, table + h), 0.0, (r, r, h))
    if closure == "full":
        r, t = _uniform(rng, ws.disc_radius_mm), _uniform(rng, ws.disc_half_thickness_mm)
        return Box("disc", (x, y, table + WHEEL_SUPPORT_MM + t), 0.0, (r, r, t))
    r, t = _uniform(rng, ws.wheel_radius_mm), _uniform(rng, ws.wheel_half_thickness_mm)
    return Box("wheel", (x, y, table + WHEEL_SUPPORT_MM + t), 0.0, (r, r, t))


def _obstacle(rng: np.random.Generator, target: Box, number: int, ws: Workspace) -> Box:
    distance = rng.uniform(*OBSTACLE_DISTANCE_MM)
    bearing = math.radians(rng.uniform(*ws.obstacle_bearing_deg))
    x = float(round(target.position_mm[0] + distance * math.cos(bearing))) + 0.0
    y = float(round(target.position_mm[1] + distance * math.sin(bearing))) + 0.0
    sx, sy = _uniform(rng, OBSTACLE_HALF_WIDTH_MM), _uniform(rng, OBSTACLE_HALF_WIDTH_MM)
    sz = _uniform(rng, OBSTACLE_HALF_HEIGHT_MM)
    roll = _uniform(rng, OBSTACLE_ROLL_DEG)
    return Box(f"O{number}", (x, y, ws.table_z_mm + sz), roll, (sx, sy, sz))


def draw_candidate(rng: np.random.Generator, seed: int, index: int, ws: Workspace = AROS) -> Candidate:
    """The next candidate from `rng`, drawn in a fixed order: grip type, closure, target (x, y,
    radius, height), obstacle count, then each obstacle (distance, bearing, half-sizes, roll). A
    hand without a precision closure draws the closure all the same (the order stays) and grips full."""
    grip_type = "side" if rng.random() < 0.5 else "above"
    closure = "full" if rng.random() < 0.5 or not ws.precision else "precision"
    target = _target(rng, grip_type, closure, ws)
    count = int(rng.choice(len(OBSTACLE_COUNT_WEIGHTS), p=OBSTACLE_COUNT_WEIGHTS))
    obstacles = tuple(_obstacle(rng, target, k + 1, ws) for k in range(count))
    return Candidate(seed, index, grip_type, closure, target, obstacles, ws.robot)


def geometry_defect(candidate: Candidate, robot: Robot) -> str:
    """Why the candidate cannot be a scene, before any solve ("" when it can): the target beyond
    COMFORT of the reach, or two objects whose footprints (the target's disc, the boxes' corner
    circles) come closer than GAP_MM."""
    target = candidate.target
    if np.linalg.norm(np.subtract(target.position_mm, robot.shoulder_mm)) > COMFORT * robot.reach_mm:
        return TOO_FAR
    objects = (target, *candidate.obstacles)
    for i, first in enumerate(objects):
        for second in objects[i + 1 :]:
            radius_first = first.half_size_mm[0] if first is target else first.footprint_mm
            apart = math.dist(first.position_mm[:2], second.position_mm[:2])
            if apart < radius_first + second.footprint_mm + GAP_MM:
                return OVERLAP
    return ""


def _vector(values: tuple[float, ...]) -> str:
    return "[" + ", ".join(repr(float(v)) for v in values) + "]"


def _object_lines(box: Box) -> list[str]:
    return [
        f'name = "{box.name}"',
        f"position = {_vector(box.position_mm)}",
        f"rpy = {_vector((box.roll_deg, 0.0, 0.0))}",
        f"half_size = {_vector(box.half_size_mm)}",
    ]


def scene_text(candidate: Candidate, name: str) -> str:
    """The candidate as a scene file, laid out as problems/P1.toml is (without [reference])."""
    description = f"{candidate.summary}; generated: seed {candidate.seed}, candidate {candidate.index}"
    lines = [
        f'name = "{name}"',
        f'description = "{description}"',
        f'robot = "{candidate.robot}"',
        "",
        "[target]",
    ]
    lines += _object_lines(candidate.target)
    lines += ["", "[grip]", f'type = "{candidate.grip_type}"', f'closure = "{candidate.closure}"']
    lines += ["", "[clearance]", f"obstacle_mm = {OBSTACLE_CLEARANCE_MM!r}"]
    lines += [f"target0_mm = {TARGET_CLEARANCE0_MM!r}"]
    for box in candidate.obstacles:
        lines += ["", "[[obstacles]]", *_object_lines(box)]
    return "\n".join(lines) + "\n"
