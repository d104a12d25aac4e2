"""Read a robot TOML file (problems/aros.toml, problems/panda.toml) into a Robot, in mm and rad.

Two ways of writing the arm, one chain: `[arm]` with modified-DH lists (ARoS, as the paper's
model is written) or `[[arm.joints]]`, one table per joint with its fixed transform and axis (a
URDF's joints, as `aros-bench robot import` writes them). docs/model.md §13 describes both.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..problem.tomlcheck import Table, load_toml
from .data import (
    ARM_POINTS,
    FINGER_POINTS,
    JOINT_KINDS,
    N_ARM,
    BarrettHand,
    Hand,
    Joint,
    LinkSphere,
    ParallelHand,
    Robot,
    SegmentSphere,
    SphereSpec,
    dh_joint,
    rpy_rotation,
)

DH_POINTS = (("shoulder", "link1"), ("elbow", "link3"), ("wrist", "link5"), ("hand", "link7"))
BARRETT_JOINTS = 4


def _segment_spheres(tables: list[Table], allowed: tuple[str, ...]) -> tuple[SphereSpec, ...]:
    specs: list[SphereSpec] = []
    for t in tables:
        spec = SegmentSphere(
            point_from=t.string("from", choices=allowed),
            point_to=t.string("to", choices=allowed),
            at=t.number("at"),
            radius_mm=t.number("radius_mm", positive=True),
        )
        if not 0.0 <= spec.at <= 1.0:
            raise t.fail("at", f"must lie in [0, 1], got {spec.at}")
        t.done()
        specs.append(spec)
    return tuple(specs)


def _link_spheres(tables: list[Table], links: tuple[str, ...]) -> tuple[SphereSpec, ...]:
    specs: list[SphereSpec] = []
    for t in tables:
        specs.append(
            LinkSphere(
                link=t.string("link", choices=links),
                centre_mm=t.vector3("centre_mm"),
                radius_mm=t.number("radius_mm", positive=True),
            )
        )
        t.done()
    return tuple(specs)


def _base(top: Table) -> tuple[tuple[float, float, float], tuple[tuple[float, float, float], ...]]:
    base = top.table("base")
    origin = base.vector3("origin_mm")
    axes = [base.vector3(k) for k in ("x_axis", "y_axis", "z_axis")]
    base.done()
    columns = np.array(axes).T
    if not np.allclose(columns.T @ columns, np.eye(3), atol=1e-9) or np.linalg.det(columns) < 0:
        raise base.fail("x_axis", "x_axis, y_axis, z_axis must be orthonormal and right-handed")
    return origin, tuple((float(a), float(b), float(c)) for a, b, c in columns)


def _limits(table: Table, lo: np.ndarray, hi: np.ndarray, home: np.ndarray, key: str = "min") -> None:
    if np.any(lo >= hi):
        raise table.fail(key, "every minimum must be below its maximum")
    if np.any(home < lo) or np.any(home > hi):
        raise table.fail(key.replace("min", "home"), "the home posture must lie within the joint limits")


def _barrett(hand: Table) -> BarrettHand:
    dims = {k: hand.number(k, positive=True) for k in ("Aw_mm", "A1_mm", "A2_mm", "A3_mm")}
    return BarrettHand(
        Aw_mm=dims["Aw_mm"],
        A1_mm=dims["A1_mm"],
        A2_mm=dims["A2_mm"],
        A3_mm=dims["A3_mm"],
        D3_mm=hand.number("D3_mm", nonnegative=True),
        phi2_rad=math.radians(hand.number("phi2_deg")),
        phi3_rad=math.radians(hand.number("phi3_deg")),
        distal_coupling=hand.number("distal_coupling", positive=True),
        finger_r=hand.vector3("finger_r"),
        finger_j=hand.vector3("finger_j"),
    )


def _dh_robot(top: Table) -> dict:
    """ARoS's form: [arm] modified DH, [joints] limits of all 11 joints, a Barrett [hand]."""
    arm = top.table("arm")
    alpha = arm.numbers("alpha_deg", N_ARM)
    a = arm.numbers("a_mm", N_ARM)
    d = arm.numbers("d_mm", N_ARM)
    arm.done()
    joints = top.table("joints")
    n = N_ARM + BARRETT_JOINTS
    lo, hi, home = (np.radians(joints.numbers(f"{k}_deg", n)) for k in ("min", "max", "home"))
    joints.done()
    _limits(joints, lo, hi, home, "min_deg")
    hand = top.table("hand")
    hand.string("kind", "barrett", choices=("barrett",))
    barrett = _barrett(hand)
    hand.done()
    spheres = top.table("spheres")
    arm_spheres = _segment_spheres(spheres.tables("arm"), ARM_POINTS)
    finger_spheres = _segment_spheres(spheres.tables("finger"), FINGER_POINTS)
    spheres.done()
    if not arm_spheres or not finger_spheres:
        raise spheres.fail("arm", "needs at least one arm sphere and one finger sphere")
    return {
        "base_link": "link0",
        "joints": tuple(dh_joint(i + 1, math.radians(alpha[i]), a[i], d[i]) for i in range(N_ARM)),
        "limits": (lo, hi, home),
        "hand": barrett,
        "arm_spheres": arm_spheres,
        "finger_spheres": finger_spheres,
        "points": DH_POINTS,
    }


def _joint(t: Table) -> tuple[Joint, tuple[float, float, float] | None]:
    """One [[arm.joints]] or [[hand.fingers]] table: the joint and its (min, max, home), in rad for
    a revolute joint and mm for a prismatic one (None for a fixed joint)."""
    kind = t.string("type", choices=JOINT_KINDS)
    rpy = t.vector3("rpy_rad", [0.0, 0.0, 0.0])
    axis = t.vector3("axis", [0.0, 0.0, 1.0])
    if kind != "fixed" and abs(math.hypot(*axis) - 1.0) > 1e-9:
        raise t.fail("axis", f"must be a unit vector, got {list(axis)}")
    joint = Joint(
        name=t.string("name"),
        link=t.string("link"),
        kind=kind,
        xyz_mm=t.vector3("xyz_mm", [0.0, 0.0, 0.0]),
        rpy_rad=rpy,
        rotation=rpy_rotation(rpy),
        axis=axis,
    )
    limits = None
    if kind != "fixed":
        unit = "rad" if kind == "revolute" else "mm"
        lo, hi, home = (t.number(f"{k}_{unit}") for k in ("min", "max", "home"))
        _limits(t, np.array([lo]), np.array([hi]), np.array([home]), f"min_{unit}")
        limits = (lo, hi, home)
    t.done()
    return joint, limits


def _parallel(hand: Table, links: tuple[str, ...]) -> tuple[ParallelHand, tuple[float, float, float]]:
    mount = hand.string("mount", choices=links)
    found = [_joint(t) for t in hand.tables("fingers")]
    hand.done()
    if len(found) < 2 or any(j.kind != "prismatic" for j, _ in found):
        raise hand.fail("fingers", "a parallel hand needs two or more prismatic [[hand.fingers]]")
    first = found[0][1]
    if any(limits != first for _, limits in found):
        raise hand.fail("fingers", "the fingers move together: give them the same min, max and home")
    assert first is not None
    return ParallelHand(mount=mount, fingers=tuple(j for j, _ in found), travel_max_mm=first[1]), first


def _chain_robot(top: Table) -> dict:
    """A URDF's form: [[arm.joints]] from the base link to the tool link, a [hand] of a kind, link spheres."""
    arm = top.table("arm")
    base_link = arm.string("base_link")
    found = [_joint(t) for t in arm.tables("joints")]
    names = {k: arm.string(k, "") for k in ARM_POINTS}
    arm.done()
    if not any(j.moves for j, _ in found):
        raise arm.fail("joints", "needs at least one revolute or prismatic joint")
    links = (base_link, *(j.link for j, _ in found))
    if len(set(links)) != len(links):
        raise arm.fail("joints", "every joint needs a link of its own")
    for key, link in names.items():
        if link and link not in links:
            raise arm.fail(key, f"no link {link!r} in the chain")
    limits = [limit for _, limit in found if limit is not None]
    hand_table = top.table("hand")
    kind = hand_table.string("kind", choices=("barrett", "parallel"))
    hand: Hand
    finger_spheres: tuple[SphereSpec, ...] = ()
    finger_links: tuple[str, ...] = ()
    if kind == "parallel":
        hand, finger_limits = _parallel(hand_table, links)
        limits.append(finger_limits)
        finger_links = tuple(f.link for f in hand.fingers)
    else:  # mounted on the tool link, its joints' limits in degrees as ARoS's [joints] gives them
        hand = _barrett(hand_table)
        given = [hand_table.numbers(f"{k}_deg", BARRETT_JOINTS) for k in ("min", "max", "home")]
        limits += [tuple(math.radians(v[i]) for v in given) for i in range(BARRETT_JOINTS)]  # type: ignore[misc]
        finger_spheres = _segment_spheres(hand_table.tables("spheres"), FINGER_POINTS)
        hand_table.done()
        if not finger_spheres:
            raise hand_table.fail("spheres", "a Barrett hand needs its finger's [[hand.spheres]]")
    spheres = _link_spheres(top.tables("spheres"), links + finger_links)
    if not spheres:
        raise top.fail("spheres", "needs at least one [[spheres]]")
    arm_spheres = tuple(s for s in spheres if isinstance(s, LinkSphere) and s.link not in finger_links)
    finger_spheres += tuple(s for s in spheres if isinstance(s, LinkSphere) and s.link in finger_links)
    lo, hi, home = (np.array([limit[k] for limit in limits]) for k in range(3))
    points = tuple((k, names[k] or (links[1] if k == "shoulder" else links[-1])) for k in ARM_POINTS)
    return {
        "base_link": base_link,
        "joints": tuple(j for j, _ in found),
        "limits": (lo, hi, home),
        "hand": hand,
        "arm_spheres": arm_spheres,
        "finger_spheres": finger_spheres,
        "points": points,
    }


def is_robot_file(path: Path) -> bool:
    """A TOML file with an [arm] table (a scene names its robot; a robot file describes one)."""
    return "arm" in load_toml(path)


def load_robot(path: Path) -> Robot:
    """Load and validate a robot file; any defect is a one-line UserError naming file and key."""
    path = Path(path)
    top = Table(load_toml(path), path)
    name = top.string("name")
    top.string("description", "")
    provenance = top.table("provenance", required=False)
    given = tuple((key, provenance.string(key)) for key in sorted(provenance.data))
    origin, rotation = _base(top)
    arm = top.table("arm")
    parts = _dh_robot(top) if arm.has("alpha_deg") else _chain_robot(top)
    top.done()
    lo, hi, home = parts.pop("limits")
    robot = Robot(
        name=name,
        base_origin_mm=origin,
        base_rotation=rotation,
        theta_min_rad=lo,
        theta_max_rad=hi,
        theta_home_rad=home,
        source=path,
        sha256=hashlib.sha256(path.read_bytes()).hexdigest(),
        provenance=given,
        **parts,
    )
    return _without_static_spheres(robot)


STATIC_SAMPLES, STATIC_TOL_MM = 16, 1e-9


def _without_static_spheres(robot: Robot) -> Robot:
    """The robot with the arm spheres no joint moves (a base's; one where axes cross) set apart:
    a row on one could never change, so the model leaves them out and the scene checks them
    (models/catalog.py). Found by moving every joint: a centre that stays put is static."""
    from .kinematics import posture

    if not any(isinstance(s, LinkSphere) for s in robot.arm_spheres):
        return robot  # ARoS: every sphere moves
    rng = np.random.default_rng(0)
    thetas = rng.uniform(robot.theta_min_rad, robot.theta_max_rad, size=(STATIC_SAMPLES, robot.n_joints))
    links = posture(robot, list(thetas.T)).links
    static = []
    for sphere in robot.arm_spheres:
        if isinstance(sphere, LinkSphere):
            centre = np.array(
                [np.broadcast_to(v, STATIC_SAMPLES) for v in links[sphere.link].apply(sphere.centre_mm)]
            )
            if np.ptp(centre, axis=1).max() <= STATIC_TOL_MM:
                static.append(sphere)
    moving = tuple(s for s in robot.arm_spheres if s not in static)
    return dataclasses.replace(robot, arm_spheres=moving, static_spheres=tuple(static))


def robot_file(name: str, beside: Path | None) -> Path:
    """Find `<name>.toml` beside a scene file first, then in the package's problems/."""
    from .. import problems_dir

    if not name or "/" in name or "\\" in name or name.startswith("."):
        raise UserError(f"{name!r} is not a plain file stem")
    candidates = ([beside / f"{name}.toml"] if beside is not None else []) + [problems_dir() / f"{name}.toml"]
    for candidate in candidates:
        if candidate.is_file():
            return candidate
    raise UserError(f"no file {name}.toml beside the scene or in the packaged problems/")
