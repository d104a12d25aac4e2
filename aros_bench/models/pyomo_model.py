"""Pyomo ConcreteModels of Pa and Pb: the algebraic source of truth (the paper's AMPL layer).

Kinematics become named Expressions per time point (`theta[t, joint]`, `frame[t, link, entry]`,
`sphere_center[t, sphere, axis]`; Pa has no t), so the .nl writer and the casadi translator
see each shared subexpression once.
"""

from __future__ import annotations

import contextlib
import sys
from collections import OrderedDict
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo

from ..problem.instance import Instance
from ..robot.frames import Scalar, is_number
from .rows import Row, model_rows, working_rows

KEPT = {"frame": "frame", "sphere": "sphere_center", "theta": "theta"}
DEEP_RECURSION = 20000  # kinematic chains nest named Expressions a few hundred levels deep


@contextlib.contextmanager
def deep_recursion() -> Iterator[None]:
    """Room for walking (or deep-copying) the nested Expressions of a model, for this block only."""
    previous = sys.getrecursionlimit()
    sys.setrecursionlimit(max(previous, DEEP_RECURSION))
    try:
        yield
    finally:
        sys.setrecursionlimit(previous)


class PyomoOps:
    """sin, cos and naming for Pyomo: every kept value becomes an entry of an Expression."""

    sin = staticmethod(pyo.sin)
    cos = staticmethod(pyo.cos)

    def __init__(self, model: pyo.ConcreteModel, prefix: tuple = ()):
        self.model = model
        self.prefix = prefix

    def keep(self, kind: str, key: tuple, value: Scalar) -> Scalar:
        if is_number(value):
            return value
        component = getattr(self.model, KEPT[kind])
        index = (*self.prefix, *key)
        component[index] = value
        return component[index]

    def at(self, prefix: tuple) -> PyomoOps:
        return PyomoOps(self.model, (*self.prefix, *prefix))


@dataclass(frozen=True)
class ProblemModel:
    instance: Instance
    model: pyo.ConcreteModel
    variable: pyo.Var  # theta_f (Pa) or theta_b (Pb), indexed by joint 1..11

    @property
    def M(self) -> int:
        """Constraint rows, as docs/model.md counts them."""
        return sum(1 for _ in self.model.component_data_objects(pyo.Constraint, active=True))

    @property
    def n_vars(self) -> int:
        return sum(1 for v in self.variable.values() if not v.fixed)


def objective_expression(instance: Instance, theta0: np.ndarray, variable: pyo.Var):
    """Σ λ_k (θ0,k − θk)² (docs/model.md §7); a weight of 1 is left out, as it always was."""
    weights = instance.scene.robot.objective_weights
    terms = ((float(theta0[j - 1]) - variable[j]) ** 2 for j in instance.joints)
    return sum(t if w == 1.0 else float(w) * t for t, w in zip(terms, weights, strict=True))


def _relation(row: Row):
    if row.lower is not None and row.lower == row.upper:
        return row.body == row.lower
    if row.upper is None:
        return row.body >= row.lower
    if row.lower is None:
        return row.body <= row.upper
    return pyo.inequality(row.lower, row.body, row.upper)


def add_rows(model: pyo.ConcreteModel, rows: list[Row]) -> None:
    blocks: OrderedDict[str, list[Row]] = OrderedDict()
    for row in rows:
        blocks.setdefault(row.block, []).append(row)
    for block, members in blocks.items():
        if members[0].index == ():
            (row,) = members
            model.add_component(block, pyo.Constraint(expr=_relation(row)))
            continue
        by_index = {row.index: row for row in members}
        index_set = pyo.Set(initialize=list(by_index), ordered=True, dimen=len(members[0].index))
        model.add_component(f"{block}_index", index_set)
        model.add_component(
            block, pyo.Constraint(index_set, rule=lambda m, *idx, rows=by_index: _relation(rows[idx]))
        )


def build_model(instance: Instance) -> ProblemModel:
    """The ConcreteModel of an instance, rows in docs/model.md's order."""
    model = pyo.ConcreteModel(name=instance.name)
    var_name = "theta_f" if instance.part == "a" else "theta_b"
    start = instance.start_rad
    variable = pyo.Var(instance.joints, initialize={j: float(start[j - 1]) for j in instance.joints})
    model.add_component(var_name, variable)
    for joint, value in instance.fixed.items():
        variable[joint].fix(value)
    for component in KEPT.values():
        model.add_component(component, pyo.Expression(pyo.Any))
    theta = [variable[j] for j in instance.joints]
    add_rows(model, model_rows(instance, theta, PyomoOps(model)))
    theta0 = instance.scene.robot.theta_home_rad
    model.objective = pyo.Objective(expr=objective_expression(instance, theta0, variable), sense=pyo.minimize)
    return ProblemModel(instance=instance, model=model, variable=variable)


def with_working_rows(problem: ProblemModel, keys: list[tuple[float, int, str]]) -> pyo.ConcreteModel:
    """A copy of a Pb's model with the adaptive working set's rows added (block `working`): what a
    solver that reads a .nl file gets in an adaptive round."""
    with deep_recursion():
        model = problem.model.clone()
    variable = model.component(problem.variable.local_name)
    theta = [variable[j] for j in problem.instance.joints]
    add_rows(model, working_rows(problem.instance, keys, theta, PyomoOps(model)))
    return model
