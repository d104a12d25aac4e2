"""Rows of degree ≤ 2 (and trig links) as numbers: the poly form's rows for solvers that take a
model rather than callbacks (Gurobi). Read off the Pyomo model with Pyomo's standard
representation, in a compiled NLP's variable and row order; nothing here knows a solver's API."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo
from pyomo.repn import generate_standard_repn

TRIG_ROWS = {"trig_sin": "sin", "trig_cos": "cos"}  # the poly model's components of trig links


@dataclass(frozen=True)
class Polynomial:
    """constant + Σ linear[k]·x[columns[k]] + Σ quadratic[k]·x[rows[k]]·x[cols[k]]"""

    constant: float
    columns: np.ndarray
    linear: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    quadratic: np.ndarray

    def at(self, x: np.ndarray) -> float:
        return float(
            self.constant + self.linear @ x[self.columns] + self.quadratic @ (x[self.rows] * x[self.cols])
        )


@dataclass(frozen=True)
class TrigLink:
    """x[value] = sin or cos of x[angle] (rad)."""

    function: str  # "sin" | "cos"
    angle: int
    value: int


@dataclass(frozen=True)
class PolyRows:
    """The poly NLP's objective and rows as data, in its row order: each row is a Polynomial
    (lbg ≤ p(x) ≤ ubg) or a TrigLink (an equality)."""

    objective: Polynomial
    rows: tuple[Polynomial | TrigLink, ...]
    branch_first: tuple[int, ...]  # the joint angles' columns: every other variable follows from them


def polynomial_rows(
    model: pyo.ConcreteModel, var_names: Sequence[str], row_names: Sequence[str], angles: Sequence[int]
) -> PolyRows:
    """The rows of `model` named `row_names` (those a compiled NLP kept: presolve may have made
    some bounds) as polynomial data over its variables `var_names`, in those orders; `angles` are
    the columns of the joint angles."""
    column = {name: k for k, name in enumerate(var_names)}
    by_name = {con.name: con for con in model.component_data_objects(pyo.Constraint, active=True)}
    (objective,) = model.component_data_objects(pyo.Objective, active=True)
    rows = [_row(by_name[name], column) for name in row_names]
    return PolyRows(_polynomial(objective.expr, column), tuple(rows), tuple(int(a) for a in angles))


def _row(con: pyo.Constraint, column: dict[str, int]) -> Polynomial | TrigLink:
    function = TRIG_ROWS.get(con.parent_component().local_name)
    if function is None:
        return _polynomial(con.body, column)
    joint = con.index()
    model = con.model()
    return TrigLink(function, column[model.theta_f[joint].name], column[_aux(model, function)[joint].name])


def _aux(model: pyo.ConcreteModel, function: str) -> pyo.Var:
    return model.sin_theta if function == "sin" else model.cos_theta


def _polynomial(expression, column: dict[str, int]) -> Polynomial:
    repn = generate_standard_repn(expression, quadratic=True, compute_values=True)
    if repn.nonlinear_expr is not None:
        raise ValueError("a row of the poly form is not polynomial of degree ≤ 2")
    pairs = [(column[a.name], column[b.name]) for a, b in repn.quadratic_vars]
    return Polynomial(
        constant=float(repn.constant),
        columns=np.array([column[v.name] for v in repn.linear_vars], dtype=int),
        linear=np.array(repn.linear_coefs, dtype=float),
        rows=np.array([i for i, _ in pairs], dtype=int),
        cols=np.array([j for _, j in pairs], dtype=int),
        quadratic=np.array(repn.quadratic_coefs, dtype=float),
    )
