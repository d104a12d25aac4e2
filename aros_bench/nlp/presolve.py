"""What AMPL's presolve would leave (docs/model.md §10): constant rows are checked
and dropped, rows linear in one variable become that variable's bounds (the tightest wins).

Works on the translated (casadi) rows: dependence and linearity are read off the expression
graph, which is fast where walking Pyomo trees through shared Expressions is not."""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import UserError

CONSTANT_ROW_TOL = 1e-9


@dataclass
class RawRow:
    name: str
    body: ca.SX
    lower: float  # -inf when absent
    upper: float  # +inf when absent


@dataclass
class Presolved:
    rows: list[RawRow]  # passed to the solver, in the model's order
    lbx: np.ndarray
    ubx: np.ndarray


def _holds(value: float, lower: float, upper: float) -> bool:
    low_ok = value >= lower - CONSTANT_ROW_TOL * max(1.0, abs(lower)) if math.isfinite(lower) else True
    high_ok = value <= upper + CONSTANT_ROW_TOL * max(1.0, abs(upper)) if math.isfinite(upper) else True
    return low_ok and high_ok


def presolve(
    rows: list[RawRow], x: ca.SX, lbx: np.ndarray, ubx: np.ndarray, var_names: list[str]
) -> Presolved:
    lbx, ubx = lbx.astype(float).copy(), ubx.astype(float).copy()
    if not rows:
        return Presolved([], lbx, ubx)
    g = ca.vertcat(*[r.body for r in rows])
    pattern = ca.jacobian_sparsity(g, x)
    depends: list[list[int]] = [[] for _ in rows]
    for r, c in zip(*pattern.get_triplet(), strict=True):
        depends[r].append(c)
    zero = np.zeros(x.numel())
    kept = []
    for row, columns in zip(rows, depends, strict=True):
        if not columns:
            value = float(ca.evalf(ca.substitute(row.body, x, ca.DM(zero))))
            if not _holds(value, row.lower, row.upper):
                raise UserError(
                    f"row {row.name} involves only fixed variables and does not hold "
                    f"(value {value:.6g}): the problem is infeasible as posed"
                )
            continue
        if len(columns) == 1 and ca.is_linear(row.body, x):
            (j,) = columns
            coef = float(ca.evalf(ca.substitute(ca.jacobian(row.body, x)[j], x, ca.DM(zero))))
            const = float(ca.evalf(ca.substitute(row.body, x, ca.DM(zero))))
            if coef != 0.0:
                for bound, is_lower_row in ((row.lower, True), (row.upper, False)):
                    if not math.isfinite(bound):
                        continue
                    limit = (bound - const) / coef
                    if (coef > 0) == is_lower_row:  # a negative coefficient turns it round
                        lbx[j] = max(lbx[j], limit)
                    else:
                        ubx[j] = min(ubx[j], limit)
                continue
        kept.append(row)
    for j, name in enumerate(var_names):
        if lbx[j] > ubx[j] + 1e-12 * max(1.0, abs(lbx[j])):
            raise UserError(
                f"the bounds that presolve derives for {name} are empty "
                f"([{lbx[j]:.6g}, {ubx[j]:.6g}]): the problem is infeasible as posed"
            )
    return Presolved(kept, lbx, ubx)
