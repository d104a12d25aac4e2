"""Robot data from a robot TOML file (problems/aros.toml): numbers only, in mm and rad."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..problem.tomlcheck import Table, load_toml

N_ARM = 7
N_JOINTS = 11
ARM_POINTS = ("shoulder", "elbow", "wrist", "hand")
FINGER_POINTS = ("knuckle", "distal", "tip")


@dataclass(frozen=True)
class SphereSpec:
    """A body sphere at point_from + at * (point_to - point_from), radius in mm."""

    point_from: str
    point_to: str
    at: float
    radius_mm: float


@dataclass(frozen=True)
class Robot:
    name: str
    base_origin_mm: tuple[float, float, float]
    base_rotation: tuple[tuple[float, float, float], ...]  # rows of R_world<-base
    alpha_rad: tuple[float, ...]
    a_mm: tuple[float, ...]
    d_mm: tuple[float, ...]
    theta_min_rad: np.ndarray
    theta_max_rad: np.ndarray
    theta_home_rad: np.ndarray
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
    arm_spheres: tuple[SphereSpec, ...]
    finger_spheres: tuple[SphereSpec, ...]
    source: Path

    @property
    def reach_mm(self) -> float:
        """Length of the stretched arm, d3 + d5 + d7 for ARoS (plus any a_i)."""
        return float(sum(abs(d) for d in self.d_mm) + sum(abs(a) for a in self.a_mm))

    @property
    def shoulder_mm(self) -> np.ndarray:
        """Shoulder S = origin of frame 1, in world coordinates (d1 along z0, a1 along x0)."""
        R = np.array(self.base_rotation)
        return (
            np.array(self.base_origin_mm)
            + R @ np.array([self.a_mm[0], 0.0, 0.0])
            + R @ (_rotx(self.alpha_rad[0]) @ np.array([0.0, 0.0, self.d_mm[0]]))
        )


def _rotx(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _sphere_specs(tables: list[Table], allowed: tuple[str, ...]) -> tuple[SphereSpec, ...]:
    specs = []
    for t in tables:
        spec = SphereSpec(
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


def load_robot(path: Path) -> Robot:
    """Load and validate a robot file; any defect is a one-line UserError naming file and key."""
    path = Path(path)
    top = Table(load_toml(path), path)
    name = top.string("name")
    top.string("description", "")
    base = top.table("base")
    origin = base.vector3("origin_mm")
    axes = [base.vector3(k) for k in ("x_axis", "y_axis", "z_axis")]
    base.done()
    columns = np.array(axes).T
    if not np.allclose(columns.T @ columns, np.eye(3), atol=1e-9) or np.linalg.det(columns) < 0:
        raise base.fail("x_axis", "x_axis, y_axis, z_axis must be orthonormal and right-handed")

    arm = top.table("arm")
    alpha = arm.numbers("alpha_deg", N_ARM)
    a = arm.numbers("a_mm", N_ARM)
    d = arm.numbers("d_mm", N_ARM)
    arm.done()

    joints = top.table("joints")
    lo = np.radians(joints.numbers("min_deg", N_JOINTS))
    hi = np.radians(joints.numbers("max_deg", N_JOINTS))
    home = np.radians(joints.numbers("home_deg", N_JOINTS))
    joints.done()
    if np.any(lo >= hi):
        raise joints.fail("min_deg", "every minimum must be below its maximum")
    if np.any(home < lo) or np.any(home > hi):
        raise joints.fail("home_deg", "the home posture must lie within the joint limits")

    hand = top.table("hand")
    dims = {k: hand.number(k, positive=True) for k in ("Aw_mm", "A1_mm", "A2_mm", "A3_mm")}
    D3 = hand.number("D3_mm", nonnegative=True)
    phi2 = math.radians(hand.number("phi2_deg"))
    phi3 = math.radians(hand.number("phi3_deg"))
    coupling = hand.number("distal_coupling", positive=True)
    finger_r = hand.vector3("finger_r")
    finger_j = hand.vector3("finger_j")
    hand.done()

    spheres = top.table("spheres")
    arm_spheres = _sphere_specs(spheres.tables("arm"), ARM_POINTS)
    finger_spheres = _sphere_specs(spheres.tables("finger"), FINGER_POINTS)
    spheres.done()
    if not arm_spheres or not finger_spheres:
        raise spheres.fail("arm", "needs at least one arm sphere and one finger sphere")
    top.done()

    return Robot(
        name=name,
        base_origin_mm=origin,
        base_rotation=tuple((float(a), float(b), float(c)) for a, b, c in columns),
        alpha_rad=tuple(math.radians(v) for v in alpha),
        a_mm=a,
        d_mm=d,
        theta_min_rad=lo,
        theta_max_rad=hi,
        theta_home_rad=home,
        Aw_mm=dims["Aw_mm"],
        A1_mm=dims["A1_mm"],
        A2_mm=dims["A2_mm"],
        A3_mm=dims["A3_mm"],
        D3_mm=D3,
        phi2_rad=phi2,
        phi3_rad=phi3,
        distal_coupling=coupling,
        finger_r=finger_r,
        finger_j=finger_j,
        arm_spheres=arm_spheres,
        finger_spheres=finger_spheres,
        source=path,
    )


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
