"""Pa in its second algebraic form, `poly`: the same rows (models/rows.py), lifted into a QCQP.

The trig model's rows are trigonometric in θ and nest the kinematic chain many levels deep, which
leaves a spatial branch-and-bound little to bound. The lifted form builds the very same rows with
another number type (`LiftedOps`), so the kinematics are not written twice:

- each free joint j gets variables s_j, c_j with the trig-defining rows s_j = sin θ_j, c_j = cos θ_j
  and the valid row s_j² + c_j² = 1; their bounds are the ranges of sin and cos over the joint's
  limits;
- every intermediate the kinematics name (frame entries, frame origins, sphere centres) that is
  quadratic becomes a variable with a defining row `lifted[key] = its expression`, bounded:
  rotation entries in [−1, 1], points within the chain's total length of the base (the triangle
  inequality); an affine one stays an expression of the variables already made;
- joint limits stay rows (M counts them) and become the θ variables' bounds too;
- every frame with a lifted entry gets its orthonormality rows RᵀR = I, RRᵀ = I (`orthonormal`):
  redundant at every lifted θ, but a relaxation without them holds boxes of "frames" that are no
  rotation. On P2a they take Gurobi's gap at 120 s from 0.19 to 0.003 (docs/global.md).

Every defining row is then at most bilinear (an entry of the parent frame times s_j, c_j or a
constant), and so is every model row (palm position, orientation, ellipsoid margins). Joints that
Pa fixes (the fingers) stay numbers. docs/global.md says why this helps and what a bound is.
"""

from __future__ import annotations

import math

import pyomo.environ as pyo
from pyomo.repn import generate_standard_repn

from ..errors import UserError
from ..problem.instance import Instance
from ..robot.data import LinkSphere
from ..robot.frames import Scalar, is_number, mul
from .pyomo_model import ProblemModel, add_rows, objective_expression
from .rows import model_rows

AXES = ("x", "y", "z")
ORTHONORMAL = True  # the poly form adds each lifted frame's RᵀR = I and RRᵀ = I (docs/global.md)


def sin_range(low: float, high: float) -> tuple[float, float]:
    """min and max of sin over [low, high] (rad): the ends and every crest or trough inside."""
    values = [math.sin(low), math.sin(high)]
    k = math.ceil((low - math.pi / 2) / math.pi)
    while math.pi / 2 + k * math.pi <= high:
        values.append(1.0 if k % 2 == 0 else -1.0)
        k += 1
    return min(values), max(values)


def cos_range(low: float, high: float) -> tuple[float, float]:
    """min and max of cos over [low, high] (rad)."""
    return sin_range(low + math.pi / 2, high + math.pi / 2)


def point_bound_mm(instance: Instance) -> float:
    """Every point of the chain (frame origins, finger points, sphere centres) lies within this
    distance of the base origin: the sum of every link length of the arm and the fingers."""
    robot = instance.scene.robot
    offsets = [
        sum(abs(v) for v in s.centre_mm)
        for s in robot.arm_spheres + robot.finger_spheres
        if isinstance(s, LinkSphere)
    ]
    return float(robot.reach_mm + robot.hand.extent_mm + max(offsets, default=0.0))


class LiftedOps:
    """The kinematics' number type for the poly form: sin and cos of a free joint are its lifted
    variables; every named intermediate becomes a bounded variable with its defining row."""

    def __init__(self, model: pyo.ConcreteModel, theta: pyo.Var, instance: Instance):
        self.model, self.theta = model, theta
        self.origin = tuple(float(v) for v in instance.scene.robot.base_origin_mm)
        self.reach = point_bound_mm(instance)
        self.index = {id(theta[j]): j for j in instance.joints if not theta[j].fixed}
        self.rotations: dict[tuple, dict[tuple[int, int], Scalar]] = {}  # frame key → (i, j) → entry
        self.lifted_frames: set[tuple] = set()  # the frames with an entry made a variable
        model.lifted = pyo.Var(pyo.Any, dense=False)
        model.lifted_def = pyo.Constraint(pyo.Any)

    def _joint(self, angle: Scalar) -> int:
        joint = self.index.get(id(angle))
        if joint is None:
            raise UserError("the poly form lifts sin and cos of a free joint only")
        return joint

    def sin(self, angle: Scalar) -> Scalar:
        if is_number(angle) or angle.is_fixed():
            return math.sin(pyo.value(angle))
        return self.model.sin_theta[self._joint(angle)]

    def cos(self, angle: Scalar) -> Scalar:
        if is_number(angle) or angle.is_fixed():
            return math.cos(pyo.value(angle))
        return self.model.cos_theta[self._joint(angle)]

    def keep(self, kind: str, key: tuple, value: Scalar) -> Scalar:
        kept = self._keep(kind, key, value)
        entry = str(key[-1])
        if kind == "frame" and entry.startswith("R"):
            self.rotations.setdefault(key[:-1], {})[(int(entry[1]) - 1, int(entry[2]) - 1)] = kept
            if kept is not value:
                self.lifted_frames.add(key[:-1])
        return kept

    def _keep(self, kind: str, key: tuple, value: Scalar) -> Scalar:
        if is_number(value) or value.polynomial_degree() <= 1:
            return value  # a number or affine in variables already made: a product of two stays quadratic
        index = (kind, *key)
        variable = self.model.lifted[index]
        if kind == "frame" and str(key[-1]).startswith("R"):
            variable.setlb(-1.0), variable.setub(1.0)
        else:  # a point: frame origin, finger point or sphere centre, mm
            axis = AXES.index(str(key[-1]))
            variable.setlb(self.origin[axis] - self.reach), variable.setub(self.origin[axis] + self.reach)
        self.model.lifted_def[index] = variable == value
        return variable

    def at(self, prefix: tuple) -> LiftedOps:
        return self  # Pa has no time points

    def add_orthonormality(self) -> None:
        """Rows RᵀR = I and RRᵀ = I of every frame with a lifted entry: redundant (they hold at every
        lifted θ, a product of rotations being one) but, bilinear in the lifted entries, they cut
        off points of the relaxation that the defining rows alone allow. A row whose body is
        constant (a column of constants) is left out."""
        rows = self.model.orthonormal = pyo.Constraint(pyo.Any)
        for key, entries in self.rotations.items():
            R = [[entries[(i, j)] for j in range(3)] for i in range(3)]
            if key not in self.lifted_frames:
                continue  # every entry a number or an angle's sine or cosine: trig_circle says it
            for a in range(3):
                for b in range(a, 3):
                    target = 1.0 if a == b else 0.0
                    column = sum(mul(R[i][a], R[i][b]) for i in range(3))
                    row = sum(mul(R[a][j], R[b][j]) for j in range(3))
                    for kind, body in (("column", column), ("row", row)):
                        if not is_number(body) and _varies(body):
                            rows[(*key, kind, a + 1, b + 1)] = body == target


def _varies(body: Scalar) -> bool:
    """Whether an expression has a term with a nonzero coefficient (it is not a constant)."""
    repn = generate_standard_repn(body, compute_values=True, quadratic=True)
    return any(c != 0 for c in (*repn.linear_coefs, *repn.quadratic_coefs)) or repn.nonlinear_expr is not None


def build_poly_model(instance: Instance, orthonormal: bool = ORTHONORMAL) -> ProblemModel:
    """The ConcreteModel of a Pa in the poly form: the trig model's rows and objective over the
    lifted variables (module docstring), rows in docs/model.md's order, then the lifting rows."""
    if instance.part != "a":
        raise UserError("the poly form is of Pa only (--part a); Pb stays in the trig form")
    model = pyo.ConcreteModel(name=f"{instance.name}_poly")
    robot = instance.scene.robot
    start = instance.start_rad
    theta = pyo.Var(instance.joints, initialize={j: float(start[j - 1]) for j in instance.joints})
    model.add_component("theta_f", theta)
    for joint, value in instance.fixed.items():
        theta[joint].fix(value)
    free = [j for j in instance.joints if not theta[j].fixed]
    for j in free:
        theta[j].setlb(float(robot.theta_min_rad[j - 1])), theta[j].setub(float(robot.theta_max_rad[j - 1]))
    limits = {j: (float(robot.theta_min_rad[j - 1]), float(robot.theta_max_rad[j - 1])) for j in free}
    model.sin_theta = pyo.Var(free, bounds=lambda m, j: sin_range(*limits[j]))
    model.cos_theta = pyo.Var(free, bounds=lambda m, j: cos_range(*limits[j]))
    for j in free:
        model.sin_theta[j].value = math.sin(float(start[j - 1]))
        model.cos_theta[j].value = math.cos(float(start[j - 1]))
    model.trig_sin = pyo.Constraint(free, rule=lambda m, j: m.sin_theta[j] == pyo.sin(theta[j]))
    model.trig_cos = pyo.Constraint(free, rule=lambda m, j: m.cos_theta[j] == pyo.cos(theta[j]))
    model.trig_circle = pyo.Constraint(free, rule=lambda m, j: m.sin_theta[j] ** 2 + m.cos_theta[j] ** 2 == 1)
    ops = LiftedOps(model, theta, instance)
    add_rows(model, model_rows(instance, [theta[j] for j in instance.joints], ops))
    if orthonormal:
        ops.add_orthonormality()
    theta0 = robot.theta_home_rad
    model.objective = pyo.Objective(expr=objective_expression(instance, theta0, theta), sense=pyo.minimize)
    return ProblemModel(instance=instance, model=model, variable=theta)


def lift_point(model: pyo.ConcreteModel, theta_rad: list[float]) -> None:
    """Set every variable of a poly model from the 11 joint angles (rad): θ, their sines and
    cosines, then each lifted variable from its defining row, in the order they were made. A point
    may lie outside the bounds by a solver's tolerance (IPOPT relaxes them by 1e−8): it is set as
    it is, not refused."""
    for j in model.theta_f:
        if not model.theta_f[j].fixed:
            model.theta_f[j].set_value(float(theta_rad[j - 1]), skip_validation=True)
    for j in model.sin_theta:
        model.sin_theta[j].set_value(math.sin(float(theta_rad[j - 1])), skip_validation=True)
        model.cos_theta[j].set_value(math.cos(float(theta_rad[j - 1])), skip_validation=True)
    for index in model.lifted_def:
        row = model.lifted_def[index]
        value = pyo.value(_defining_expression(row, model.lifted[index]))
        model.lifted[index].set_value(value, skip_validation=True)


def _defining_expression(row, variable):
    """The expression a lifted variable stands for, from its row `variable == expression`."""
    left, right = row.expr.args
    return right if left is variable else left
