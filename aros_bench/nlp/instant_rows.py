"""Pb's rows at one instant as casadi functions of the bounce posture, with every scene number a
parameter: one set of functions per robot and object count serves every scene and every Δ.

The rows come from models/rows.py (`bounce_point_rows`), the same definitions the Pyomo model
uses; only the object data and the instant are symbols here instead of numbers. The motion law is
affine in θb, so the rows at instant τ depend on τ only through s(τ), q(τ) and τ itself (the
target's shrinking clearance), which are inputs computed in numpy by problem/motion.py.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from types import SimpleNamespace
from typing import cast

import casadi as ca
import numpy as np

from ..models.rows import bounce_point_rows
from ..problem.instance import Instance, limited_joints
from ..problem.motion import bounce_profile, direct_profile, joint_from_profiles
from ..robot.data import Robot

OBJECT_PARAMS = 15  # centre (3, mm), axes x̂ ŷ ẑ as columns (9), semi-axes (3, mm)
INPUTS = ("theta_b", "theta_0", "theta_f", "instant", "objects", "clearance")


class CasadiOps:
    """sin and cos for casadi SX; values are shared by the expression graph, so nothing is named."""

    sin = staticmethod(ca.sin)
    cos = staticmethod(ca.cos)

    def keep(self, kind: str, key: tuple, value):
        return value

    def at(self, prefix: tuple) -> CasadiOps:
        return self


def _symbolic_object(name: str, values: ca.SX) -> SimpleNamespace:
    rotation = np.empty((3, 3), dtype=object)
    for k in range(3):
        for i in range(3):
            rotation[i, k] = values[3 + 3 * k + i]
    return SimpleNamespace(
        name=name,
        position_mm=tuple(values[i] for i in range(3)),
        rotation=rotation,
        half_size_mm=tuple(values[12 + k] for k in range(3)),
    )


@dataclass(frozen=True)
class PointShape:
    """What the assembly needs to know of the one-point rows, without the functions themselves
    (kept beside the compiled library, so a cached engine loads without rebuilding them)."""

    n_limit_rows: int  # the joint-limit rows come first, then objects × spheres
    n_objects: int
    n_spheres: int
    bounds: tuple[tuple[float | None, float | None], ...]  # (lower, upper) of each row
    linear: tuple[bool, ...]  # which rows are affine in θb (structurally)
    depends: tuple[tuple[int, ...], ...]  # the joints (0-based) each row depends on (structurally)

    @property
    def n_rows(self) -> int:
        return len(self.bounds)

    def to_json(self) -> dict:
        return {
            "n_limit_rows": self.n_limit_rows,
            "n_objects": self.n_objects,
            "n_spheres": self.n_spheres,
            "bounds": [list(b) for b in self.bounds],
            "linear": list(self.linear),
            "depends": [list(d) for d in self.depends],
        }

    @classmethod
    def from_json(cls, data: dict) -> PointShape:
        return cls(
            n_limit_rows=int(data["n_limit_rows"]),
            n_objects=int(data["n_objects"]),
            n_spheres=int(data["n_spheres"]),
            bounds=tuple((low, high) for low, high in data["bounds"]),
            linear=tuple(bool(v) for v in data["linear"]),
            depends=tuple(tuple(int(j) for j in d) for d in data["depends"]),
        )


@dataclass(frozen=True)
class PointFunctions:
    """rows, their Jacobian in θb and the λ-weighted Hessian in θb (lower triangle), at one instant.

    Inputs (INPUTS): θb (11, rad), θ0 (11, rad), θf (11, rad), instant (s(τ), q(τ), τ),
    objects (OBJECT_PARAMS per object, obstacles then the target), clearance (ε_obs, ε0; mm);
    the Hessian takes λ (one per row) last."""

    rows: ca.Function
    jac: ca.Function  # transposed: 11 × rows, so that instants map side by side
    hess: ca.Function
    shape: PointShape

    def functions(self) -> list[ca.Function]:
        """What the compiled library holds; `adj1_…` lets casadi differentiate the rows in
        reverse mode (casadi's solvers build a multiplier function that needs it)."""
        return [self.rows, self.jac, self.hess, self.rows.reverse(1)]


FUNCTION_NAMES = ("aros_point_rows", "aros_point_jac", "aros_point_hess", "adj1_aros_point_rows")


def robot_key(robot: Robot) -> str:
    """The robot's numbers (kinematics, spheres, home posture) exactly, as text: arrays by their
    bytes, so that no print precision can make two robots one."""
    parts = []
    for item in dataclasses.fields(robot):
        value = getattr(robot, item.name)
        shown = (
            f"{value.dtype}{value.shape}{value.tobytes().hex()}"
            if isinstance(value, np.ndarray)
            else repr(value)
        )
        parts.append(f"{item.name}={shown}")
    return ";".join(parts)


_BUILT: dict[tuple[str, int], PointFunctions] = {}


def _point_functions(robot: Robot, n_objects: int) -> PointFunctions:
    n_joints = robot.n_joints
    theta_b = ca.SX.sym("theta_b", n_joints)
    theta_0 = ca.SX.sym("theta_0", n_joints)
    theta_f = ca.SX.sym("theta_f", n_joints)
    instant = ca.SX.sym("instant", 3)
    objects = ca.SX.sym("objects", OBJECT_PARAMS * n_objects)
    clearance = ca.SX.sym("clearance", 2)
    symbolic = [
        _symbolic_object(f"object{k}", objects[OBJECT_PARAMS * k : OBJECT_PARAMS * (k + 1)])
        for k in range(n_objects)
    ]
    scene = SimpleNamespace(
        robot=robot,
        obstacles=symbolic[:-1],
        target=symbolic[-1],
        obstacle_clearance_mm=clearance[0],
        target_clearance0_mm=clearance[1],
    )
    s, q, tau = instant[0], instant[1], instant[2]
    theta = [joint_from_profiles(s, q, theta_0[j], theta_f[j], theta_b[j]) for j in range(n_joints)]
    at_instant = SimpleNamespace(scene=scene, limited_joints=limited_joints(robot))
    limits, clear = bounce_point_rows(cast(Instance, at_instant), tau, theta, CasadiOps())
    rows = [*limits, *clear]
    body = ca.vertcat(*[ca.SX(row.body) for row in rows])
    inputs = [theta_b, theta_0, theta_f, instant, objects, clearance]
    jacobian = ca.jacobian(body, theta_b)
    curved = ca.jacobian_sparsity(ca.vec(jacobian), theta_b).get_triplet()[0]
    linear = np.ones(body.numel(), dtype=bool)
    linear[np.asarray(curved, dtype=int) % body.numel()] = False
    lam = ca.SX.sym("lam", body.numel())
    hessian = ca.tril(ca.hessian(ca.dot(lam, body), theta_b)[0])
    jac_t = jacobian.T
    depends: list[list[int]] = [[] for _ in rows]
    for joint, r in zip(*jac_t.sparsity().get_triplet(), strict=True):
        depends[r].append(joint)
    shape = PointShape(
        n_limit_rows=len(limits),
        n_objects=n_objects,
        n_spheres=len(clear) // n_objects,
        bounds=tuple((row.lower, row.upper) for row in rows),
        linear=tuple(bool(v) for v in linear),
        depends=tuple(tuple(sorted(d)) for d in depends),
    )
    return PointFunctions(
        rows=ca.Function(FUNCTION_NAMES[0], inputs, [body], list(INPUTS), ["rows"]),
        jac=ca.Function(FUNCTION_NAMES[1], inputs, [jac_t], list(INPUTS), ["jac_t"]),
        hess=ca.Function(FUNCTION_NAMES[2], [*inputs, lam], [hessian], [*INPUTS, "lam"], ["hess"]),
        shape=shape,
    )


def point_functions(robot: Robot, n_objects: int) -> PointFunctions:
    """Built once per robot and object count in a process."""
    key = (robot_key(robot), n_objects)
    if key not in _BUILT:
        _BUILT[key] = _point_functions(robot, n_objects)
    return _BUILT[key]


def object_params(instance: Instance) -> np.ndarray:
    """The objects input: obstacles in the scene's order, then the target."""
    scene = instance.scene
    values: list[float] = []
    for obj in [*scene.obstacles, scene.target]:
        values.extend(obj.position_mm)
        values.extend(np.asarray(obj.rotation, dtype=float).ravel(order="F"))
        values.extend(obj.half_size_mm)
    return np.array(values, dtype=float)


def instants(taus: np.ndarray) -> np.ndarray:
    """The instant input for each τ, as columns (3 × len(τ)): s(τ), q(τ), τ."""
    taus = np.asarray(taus, dtype=float)
    return np.vstack([direct_profile(taus), bounce_profile(taus), taus])


def fixed_inputs(instance: Instance) -> list[np.ndarray]:
    """θ0, θf, objects and clearances of an instance: the inputs shared by all its instants."""
    scene = instance.scene
    return [
        np.asarray(scene.robot.theta_home_rad, dtype=float),
        np.asarray(instance.final_posture_rad, dtype=float),
        object_params(instance),
        np.array([scene.obstacle_clearance_mm, scene.target_clearance0_mm], dtype=float),
    ]
