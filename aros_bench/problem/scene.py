"""Scene files (problems/P*.toml, docs/model.md §13): load, validate, and hold as dataclasses.

Scene files are in mm and degrees; the dataclasses hold mm and rad.
"""

from __future__ import annotations

import functools
import hashlib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import problems_dir
from ..errors import UserError
from ..robot.data import Robot
from ..robot.robot_file import load_robot, robot_file
from .tomlcheck import Table, load_toml

GRIP_TYPES = ("side", "above")
RESERVED_NAMES = frozenset({"joint_low", "joint_high"})  # the "object" of a working-set joint row
SCENE_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")  # it names problems, files and columns
CLOSURES = ("full", "precision")
# Sane ranges for scene values: the arm reaches under 1 m, so anything beyond 10 m is a typo or a
# unit slip (and a value like 1e308 overflows the kinematics).
MAX_COORDINATE_MM = 10_000.0  # positions and semi-axes, mm
MAX_CLEARANCE_MM = 1_000.0  # ε_obs and ε0, mm
MAX_ANGLE_DEG = 360.0  # rpy, deg
METRE_LIKE_MM = 10.0  # a scene whose every coordinate and semi-axis is this small was written in m


def rotation_rpy(rpy_rad: tuple[float, float, float]) -> np.ndarray:
    """R = Rz(roll) Ry(pitch) Rx(yaw), ARoS convention: rpy[0] turns about z, rpy[2] about x."""
    roll, pitch, yaw = rpy_rad
    cz, sz = math.cos(roll), math.sin(roll)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]])
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]])
    R = Rz @ Ry @ Rx
    R[np.abs(R) < 1e-15] = 0.0  # exact zeros keep the algebraic rows short
    return R


@dataclass(frozen=True)
class SceneObject:
    """An ellipsoid: centre (mm), orientation, semi-axes (mm) along its own x, y, z."""

    name: str
    position_mm: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]
    half_size_mm: tuple[float, float, float]

    @functools.cached_property
    def rotation(self) -> np.ndarray:
        """Columns are the object's axes x̂, ŷ, ẑ in world coordinates (read-only, computed once)."""
        rotation = rotation_rpy(self.rpy_rad)
        rotation.setflags(write=False)
        return rotation


@dataclass(frozen=True)
class Reference:
    """The θf that Pb uses, and how it was obtained."""

    theta_f_rad: np.ndarray
    obtained: str


@dataclass(frozen=True)
class Scene:
    name: str
    description: str
    robot: Robot
    target: SceneObject
    grip_type: str
    closure: str
    obstacle_clearance_mm: float
    target_clearance0_mm: float
    obstacles: tuple[SceneObject, ...]
    reference: Reference | None
    file: Path
    sha256: str = field(repr=False)
    given: str = ""  # the path as the user named it (relative stays relative)

    @property
    def shown(self) -> str:
        """How messages name the file: as the user gave it; a packaged scene as problems/NAME (a
        scene of the packaged suite as problems/suite/NAME)."""
        if self.file.is_relative_to(problems_dir().resolve()):
            return scene_file_label(self.file)
        return self.given or str(self.file)


def _radians3(degrees: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, z = (math.radians(v) for v in degrees)
    return x, y, z


def _object(t: Table, default_name: str) -> SceneObject:
    name = t.string("name", default_name)
    obj = SceneObject(
        name=name,
        position_mm=t.vector3("position", most=MAX_COORDINATE_MM),
        rpy_rad=_radians3(t.vector3("rpy", [0.0, 0.0, 0.0], most=MAX_ANGLE_DEG)),
        half_size_mm=t.vector3("half_size", positive=True, most=MAX_COORDINATE_MM),
    )
    t.done()
    return obj


def load_scene(path: Path | str) -> Scene:
    """Load and validate a scene file; any defect is one UserError naming the file and key."""
    path = Path(path)
    raw = path.read_bytes() if path.is_file() else None
    top = Table(load_toml(path), path)
    name = top.string("name")
    if not SCENE_NAME.match(name):
        raise top.fail("name", f"must be letters, digits, '_', '-' or '.', got {name!r}")
    description = top.string("description", "")
    robot_name = top.string("robot", "aros")
    target = _object(top.table("target"), "target")
    grip = top.table("grip")
    grip_type = grip.string("type", choices=GRIP_TYPES)
    closure = grip.string("closure", choices=CLOSURES)
    grip.done()
    clearance = top.table("clearance", required=False)
    obstacle_clearance = clearance.number("obstacle_mm", 5.0, nonnegative=True, most=MAX_CLEARANCE_MM)
    target_clearance0 = clearance.number("target0_mm", 10.0, nonnegative=True, most=MAX_CLEARANCE_MM)
    clearance.done()
    obstacles = tuple(_object(t, f"O{i + 1}") for i, t in enumerate(top.tables("obstacles")))
    names = [target.name] + [o.name for o in obstacles]
    if len(set(names)) != len(names):
        raise top.fail("obstacles", f"object names must be distinct, got {names}")
    reserved = sorted(set(names) & RESERVED_NAMES)
    if reserved:
        raise top.fail("obstacles", f"{reserved[0]!r} names a joint-limit row, not an object: rename it")
    try:
        found = robot_file(robot_name, path.parent)
    except UserError as exc:
        raise top.fail("robot", str(exc)) from None
    robot = load_robot(found)
    reference = None
    if top.has("reference"):
        ref = top.table("reference")
        theta_f = robot.from_degrees(ref.numbers("theta_f_deg", robot.n_joints))  # a slide's in mm
        reference = Reference(theta_f_rad=theta_f, obtained=ref.string("obtained", ""))
        ref.done()
    top.done()
    distance = float(np.linalg.norm(np.array(target.position_mm) - robot.shoulder_mm))
    if distance >= robot.reach_mm:
        metres = looks_like_metres((target, *obstacles))
        hint = " (scene files are in mm: these values look like metres)" if metres else ""
        raise top.fail(
            "target.position",
            f"out of reach: {distance:.1f} mm from the shoulder, "
            f"the arm reaches {robot.reach_mm:.1f} mm{hint}",
        )
    return Scene(
        name=name,
        description=description,
        robot=robot,
        target=target,
        grip_type=grip_type,
        closure=closure,
        obstacle_clearance_mm=obstacle_clearance,
        target_clearance0_mm=target_clearance0,
        obstacles=obstacles,
        reference=reference,
        file=path.resolve(),
        sha256=hashlib.sha256(raw or b"").hexdigest(),
        given=str(path),
    )


class SceneWarning(UserWarning):
    """A scene that loads but is probably not what its author meant."""


def looks_like_metres(objects: tuple[SceneObject, ...]) -> bool:
    """Every position and semi-axis below METRE_LIKE_MM: a scene written in m, not mm."""
    return max(abs(v) for obj in objects for v in (*obj.position_mm, *obj.half_size_mm)) < METRE_LIKE_MM


def scene_warnings(scene: Scene) -> list[str]:
    """What looks wrong in a valid scene: an obstacle that surely overlaps the target (their centres
    are closer than the sum of their smallest semi-axes), or values that look like metres."""
    found = []
    target = scene.target
    for obstacle in scene.obstacles:
        gap = float(np.linalg.norm(np.subtract(obstacle.position_mm, target.position_mm)))
        if gap < min(obstacle.half_size_mm) + min(target.half_size_mm):
            found.append(f"{scene.shown}: obstacle {obstacle.name} overlaps the target {target.name}")
    if looks_like_metres((target, *scene.obstacles)):
        found.append(
            f"{scene.shown}: every position and half_size is below {METRE_LIKE_MM:g}: "
            "scene files are in mm, these look like metres"
        )
    return found


PACKAGED_PREFIX = "problems/"  # a record's scene_file for a packaged scene, valid on any install


def scene_file_label(path: Path) -> str:
    """What a record keeps as its scene_file: `problems/P1.toml` for a packaged scene, and
    `problems/suite/s000.toml` for one of the packaged suite (so committed records verify on any
    clone or install), the absolute path of any other scene file."""
    path = Path(path).resolve()
    packaged = problems_dir().resolve()
    if path.is_relative_to(packaged):
        return PACKAGED_PREFIX + path.relative_to(packaged).as_posix()
    return str(path)


def scene_file_path(label: str) -> Path:
    """The file a record's scene_file names (the inverse of scene_file_label)."""
    if label.startswith(PACKAGED_PREFIX) and not Path(label).is_absolute():
        return problems_dir() / label.removeprefix(PACKAGED_PREFIX)
    return Path(label)


def packaged_scene_file(name: str) -> Path:
    """problems/<name>.toml of the package, for the named problems P1..P4."""
    candidate = problems_dir() / f"{name}.toml"
    if not candidate.is_file() or name == "aros":
        raise UserError(f"unknown scene {name!r}")
    return candidate
