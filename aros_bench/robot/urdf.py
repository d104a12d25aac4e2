"""A URDF's arm chain, hand and collision spheres, as the parts of a robot file (robot_toml.py).

yourdfpy reads the URDF (imported here, lazily: `aros-bench --help` must not pay for it). The chain
is the URDF's joints from its root link to the tool link; a `parallel` hand is the prismatic joints
that hang off the chain (a mimic of the first moves with it), a `barrett` hand is today's Barrett
hand (its numbers from the packaged aros.toml) on the tool link.

Spheres (docs/model.md §13): a collision sphere is kept as it is; a collision cylinder of radius r
and length L becomes a row of n = ⌈L / r⌉ + 1 spheres along its axis, centres spaced s = L/(n − 1)
≤ r from one end disc to the other, each of radius √(r² + (s/2)²): a point of the cylinder lies
within s/2 of a centre along the axis and within r across it, so the row covers the cylinder and is
never smaller than it (at most 12 % wider). A sphere inside another of the same link is dropped (a
capsule's end spheres lie inside its row's end spheres).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import UserError

HAND_KINDS = ("barrett", "parallel")
CONTAINED_TOL_MM = 1e-9
ROTATION_TOL = 1e-12


@dataclass(frozen=True)
class JointPart:
    name: str
    link: str
    kind: str
    xyz_mm: tuple[float, float, float]
    rpy_rad: tuple[float, float, float]
    axis: tuple[float, float, float]
    limits: tuple[float, float, float] | None  # (min, max, home): rad, or mm for a prismatic joint


@dataclass(frozen=True)
class SpherePart:
    link: str
    centre_mm: tuple[float, float, float]
    radius_mm: float


@dataclass
class RobotParts:
    """What `aros-bench robot import` writes: everything a robot file of the chain form holds."""

    name: str
    description: str
    provenance: dict[str, str]
    base_link: str
    joints: list[JointPart]
    hand_kind: str
    mount: str
    fingers: list[JointPart] = field(default_factory=list)
    barrett: dict = field(default_factory=dict)  # the [hand] table of aros.toml, for a Barrett hand
    spheres: list[SpherePart] = field(default_factory=list)
    points: dict[str, str] = field(default_factory=dict)


def rpy_of(matrix: np.ndarray) -> tuple[float, float, float]:
    """Roll, pitch, yaw (rad) with R = Rz(yaw) Ry(pitch) Rx(roll), checked against the matrix."""
    from .data import rpy_rotation

    R = np.asarray(matrix)[:3, :3]
    roll = math.atan2(R[2, 1], R[2, 2])
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    yaw = math.atan2(R[1, 0], R[0, 0])
    rpy = tuple(v + 0.0 if v != 0 else 0.0 for v in (roll, pitch, yaw))
    if np.max(np.abs(np.array(rpy_rotation(rpy)) - R)) > ROTATION_TOL:  # type: ignore[arg-type]
        raise UserError("a URDF origin's rotation cannot be written as roll, pitch, yaw")
    return rpy  # type: ignore[return-value]


def _mm(values: np.ndarray) -> tuple[float, float, float]:
    x, y, z = (float(v) * 1000.0 + 0.0 for v in values)
    return x, y, z


def _load(path: Path):  # -> yourdfpy.URDF
    import yourdfpy

    try:
        return yourdfpy.URDF.load(
            str(path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
        )
    except Exception as exc:  # yourdfpy raises what lxml and its own checks raise
        raise UserError(f"{path}: not a URDF yourdfpy can read: {exc}") from None


def _root(urdf, path: Path) -> str:
    children = {j.child for j in urdf.robot.joints}
    roots = [link.name for link in urdf.robot.links if link.name not in children]
    if len(roots) != 1:
        raise UserError(f"{path}: expected one root link, found {len(roots)}")
    return roots[0]


def _chain(urdf, root: str, tool: str, path: Path) -> list:
    by_child = {j.child: j for j in urdf.robot.joints}
    if tool not in urdf.link_map:
        raise UserError(f"{path}: no link {tool!r} (--tool); links: {', '.join(urdf.link_map)}")
    chain, link = [], tool
    while link != root:
        joint = by_child[link]
        chain.append(joint)
        link = joint.parent
    return chain[::-1]


def _joint_part(joint, home: dict[str, float], path: Path) -> JointPart:
    kind = {"revolute": "revolute", "continuous": "revolute", "prismatic": "prismatic", "fixed": "fixed"}
    if joint.type not in kind:
        raise UserError(
            f"{path}: joint {joint.name}: type {joint.type!r} is not revolute, prismatic or fixed"
        )
    moving = kind[joint.type] != "fixed"
    limits = None
    if moving:
        if joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
            raise UserError(
                f"{path}: joint {joint.name}: needs <limit lower upper> (the model bounds every joint)"
            )
        scale = 1000.0 if joint.type == "prismatic" else 1.0
        lo, hi = joint.limit.lower * scale, joint.limit.upper * scale
        value = home.get(joint.name, 0.0 if lo <= 0.0 <= hi else (lo + hi) / 2) * scale
        limits = (lo, hi, min(max(value, lo), hi) + 0.0)
    axis = tuple(float(v) + 0.0 for v in (joint.axis if moving else (0.0, 0.0, 1.0)))
    return JointPart(
        name=joint.name,
        link=joint.child,
        kind=kind[joint.type],
        xyz_mm=_mm(joint.origin[:3, 3]) if joint.origin is not None else (0.0, 0.0, 0.0),
        rpy_rad=rpy_of(joint.origin) if joint.origin is not None else (0.0, 0.0, 0.0),
        axis=axis,  # type: ignore[arg-type]
        limits=limits,
    )


def _fingers(urdf, chain_links: set[str], chain_joints: set[str], home: dict, path: Path) -> list:
    prismatic = [
        j
        for j in urdf.robot.joints
        if j.type == "prismatic" and j.parent in chain_links and j.name not in chain_joints
    ]
    if len(prismatic) < 2:
        raise UserError(
            f"{path}: --hand parallel needs two prismatic finger joints off the chain, found {len(prismatic)}"
        )
    driver = next((j for j in prismatic if j.mimic is None), prismatic[0])
    for j in prismatic:
        if j is not driver and (
            j.mimic is None
            or j.mimic.joint != driver.name
            or j.mimic.multiplier != 1.0
            or (j.mimic.offset or 0.0) != 0.0
        ):
            raise UserError(f"{path}: finger joint {j.name} must mimic {driver.name} one to one")
    if len({j.parent for j in prismatic}) != 1:
        raise UserError(f"{path}: the finger joints hang from different links")
    parts = [_joint_part(j, home, path) for j in [driver, *(j for j in prismatic if j is not driver)]]
    return [JointPart(**{**p.__dict__, "limits": parts[0].limits}) for p in parts]


def cylinder_row(radius_mm: float, length_mm: float) -> tuple[list[float], float]:
    """Axial positions (mm, from the cylinder's centre) and radius of the spheres covering it."""
    n = math.ceil(length_mm / radius_mm) + 1
    spacing = length_mm / (n - 1)
    return [-length_mm / 2 + k * spacing for k in range(n)], math.hypot(radius_mm, spacing / 2)


def _link_spheres(link, path: Path) -> list[SpherePart]:
    found = []
    for shape in link.collisions:
        origin = shape.origin if shape.origin is not None else np.eye(4)
        geometry = shape.geometry
        if geometry.sphere is not None:
            found.append(SpherePart(link.name, _mm(origin[:3, 3]), geometry.sphere.radius * 1000.0))
        elif geometry.cylinder is not None:
            along, radius = cylinder_row(geometry.cylinder.radius * 1000.0, geometry.cylinder.length * 1000.0)
            for z in along:
                centre = origin[:3, 3] * 1000.0 + origin[:3, :3] @ np.array([0.0, 0.0, z])
                found.append(SpherePart(link.name, tuple(float(v) + 0.0 for v in centre), radius))  # type: ignore[arg-type]
        else:
            raise UserError(
                f"{path}: link {link.name}: a collision box or mesh; only spheres and cylinders become "
                "spheres (give --spheres with a URDF whose collision shapes are spheres and cylinders)"
            )
    kept = []
    for i, s in enumerate(found):
        inside = any(
            math.dist(s.centre_mm, o.centre_mm) + s.radius_mm <= o.radius_mm + CONTAINED_TOL_MM
            and (o.radius_mm > s.radius_mm or j < i)
            for j, o in enumerate(found)
            if j != i
        )
        if not inside:
            kept.append(s)
    return kept


def _srdf_home(path: Path) -> tuple[dict[str, float], str]:
    """example-robot-data's convention: ../srdf/<stem without _collision>.srdf, group_state "default"."""
    import xml.etree.ElementTree as ET

    stem = path.stem.removesuffix("_collision")
    srdf = path.parent.parent / "srdf" / f"{stem}.srdf"
    if not srdf.is_file():
        return {}, "0 rad where within the limits, else mid-range"
    for state in ET.parse(srdf).getroot().iter("group_state"):
        if state.get("name") == "default":
            values = {j.get("name", ""): float(j.get("value", "0")) for j in state.iter("joint")}
            return values, f"srdf/{srdf.name} group_state default"
    return {}, "0 rad where within the limits, else mid-range"


def barrett_table() -> dict:
    """Today's Barrett hand: the [hand] numbers, the hand joints' limits and finger spheres of aros.toml."""
    from .. import problems_dir

    data = tomllib.loads((problems_dir() / "aros.toml").read_text())
    joints = data["joints"]
    return {
        **data["hand"],
        **{f"{k}_deg": joints[f"{k}_deg"][7:] for k in ("min", "max", "home")},
        "spheres": data["spheres"]["finger"],
    }


def urdf_parts(path: Path, tool: str, hand: str, spheres_from: Path | None) -> RobotParts:
    """The robot-file parts of a URDF's chain from its root to `tool`, with a hand of that kind."""
    urdf = _load(path)
    root = _root(urdf, path)
    home, home_rule = _srdf_home(path)
    chain = _chain(urdf, root, tool, path)
    joints = [_joint_part(j, home, path) for j in chain]
    if not any(j.limits is not None for j in joints):
        raise UserError(f"{path}: no revolute or prismatic joint between {root} and {tool}")
    links = {root, *(j.link for j in joints)}
    parts = RobotParts(
        name=urdf.robot.name,
        description="",
        provenance={"home": home_rule},
        base_link=root,
        joints=joints,
        hand_kind=hand,
        mount=tool,
    )
    if hand == "parallel":
        parts.fingers = _fingers(urdf, links, {j.name for j in chain}, home, path)
        parts.mount = next(j.parent for j in urdf.robot.joints if j.name == parts.fingers[0].name)
    else:
        parts.barrett = barrett_table()
    geometry = urdf if spheres_from is None else _load(spheres_from)
    body = [*sorted(links, key=[root, *(j.link for j in joints)].index), *(f.link for f in parts.fingers)]
    for link in body:
        if link not in geometry.link_map:
            raise UserError(f"{spheres_from or path}: no link {link!r} for its collision spheres")
        parts.spheres += _link_spheres(geometry.link_map[link], spheres_from or path)
    if not parts.spheres:
        raise UserError(f"{spheres_from or path}: no collision spheres or cylinders on the chain's links")
    moving = [j.link for j in joints if j.limits is not None]
    parts.points = {
        "shoulder": moving[0],
        "elbow": moving[len(moving) // 2],
        "wrist": moving[max(len(moving) - 2, 0)],
        "hand": tool,
    }
    return parts
