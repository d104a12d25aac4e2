"""The compiled NLP: the only thing solvers see.

    min f(x)  s.t.  lbg ≤ g(x) ≤ ubg,  lbx ≤ x ≤ ubx

built once from a Pyomo model (after presolve) with casadi as the evaluation engine. Solvers get
numeric callbacks (f, ∇f, g, sparse Jacobian, sparse lower-triangle Lagrangian Hessian) and, for
casadi-based solvers, the symbolic problem itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np
import pyomo.environ as pyo
from scipy import sparse

from ..models.export import NL_OPTIONS
from ..models.pyomo_model import deep_recursion
from .presolve import RawRow, presolve
from .to_casadi import Translator


@dataclass
class CompiledNLP:
    name: str
    n: int
    m: int
    x0: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    row_names: list[str]
    var_names: list[str]
    symbolic: dict  # {"x": SX, "f": SX, "g": SX}, for solvers built on casadi
    M: int  # rows of the model before presolve
    source: pyo.ConcreteModel | None = field(default=None, repr=False)
    _functions: dict = field(default_factory=dict, repr=False)

    # --- the same reduced problem as an AMPL .nl, for solvers that read files ----------------
    def write_nl(self, path: Path) -> Path:
        """Write the reduced problem (rows = m, bounds = lbx/ubx, start = x0) with .row/.col names."""
        if self.source is None:
            raise ValueError("this NLP was not compiled from a Pyomo model")
        with deep_recursion():
            self._write_reduced_nl(self.source, Path(path))
        return Path(path)

    def _write_reduced_nl(self, source: pyo.ConcreteModel, path: Path) -> None:
        clone = source.clone()
        kept = set(self.row_names)
        for con in clone.component_data_objects(pyo.Constraint, active=True):
            if con.name not in kept:
                con.deactivate()
        by_name = {v.name: v for v in clone.component_data_objects(pyo.Var) if not v.fixed}
        for j, name in enumerate(self.var_names):
            var = by_name[name]
            var.setlb(None if math.isinf(self.lbx[j]) else float(self.lbx[j]))
            var.setub(None if math.isinf(self.ubx[j]) else float(self.ubx[j]))
            var.set_value(float(self.x0[j]), skip_validation=True)
        clone.write(str(path), format="nl", io_options=NL_OPTIONS)

    # --- numeric callbacks (casadi Functions, compiled lazily, shared) -------------------------
    def _fn(self, key: str) -> ca.Function:
        if key not in self._functions:
            x, f, g = self.symbolic["x"], self.symbolic["f"], self.symbolic["g"]
            if key == "f":
                fn = ca.Function("f", [x], [f])
            elif key == "grad":
                fn = ca.Function("grad_f", [x], [ca.gradient(f, x)])
            elif key == "g":
                fn = ca.Function("g", [x], [g])
            elif key == "jac":
                fn = ca.Function("jac_g", [x], [ca.jacobian(g, x)])
            elif key == "hess":
                sigma = ca.SX.sym("sigma")
                lam = ca.SX.sym("lam", self.m)
                lagrangian = sigma * f + (ca.dot(lam, g) if self.m else 0)
                hessian = ca.tril(ca.hessian(lagrangian, x)[0])
                fn = ca.Function("hess_l", [x, sigma, lam], [hessian])
            else:
                raise KeyError(key)
            self._functions[key] = fn
        return self._functions[key]

    def build_functions(self) -> None:
        """Generate every numeric callback now (else the first solver to ask pays for it)."""
        for key in ("f", "grad", "g", "jac", "hess"):
            self._fn(key)

    def f(self, x: np.ndarray) -> float:
        return float(self._fn("f")(x))

    def grad(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self._fn("grad")(x), dtype=float).ravel()

    def g(self, x: np.ndarray) -> np.ndarray:
        return np.asarray(self._fn("g")(x), dtype=float).ravel()

    def jac(self, x: np.ndarray) -> sparse.csc_matrix:
        """Jacobian of g, m × n, with the structural sparsity of the model."""
        return _to_scipy(self._fn("jac")(x))

    @property
    def jac_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return _structure(self._fn("jac").sparsity_out(0))

    def hess(self, x: np.ndarray, obj_factor: float, lam: np.ndarray) -> sparse.csc_matrix:
        """Lower triangle of ∇²(σ f + λᵀ g), n × n."""
        return _to_scipy(self._fn("hess")(x, obj_factor, lam if self.m else np.zeros(0)))

    @property
    def hess_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return _structure(self._fn("hess").sparsity_out(0))

    @property
    def equality(self) -> np.ndarray:
        return self.lbg == self.ubg


def _structure(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sp.get_triplet()
    return np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)


def _to_scipy(dm: ca.DM) -> sparse.csc_matrix:
    sp = dm.sparsity()
    colind = np.asarray(sp.colind(), dtype=int)
    row = np.asarray(sp.row(), dtype=int)
    data = np.asarray(dm.nonzeros(), dtype=float)
    return sparse.csc_matrix((data, row, colind), shape=dm.shape)


def compile_model(model: pyo.ConcreteModel, name: str | None = None) -> CompiledNLP:
    """Translate a Pyomo model with one objective into a CompiledNLP, after presolve."""
    with deep_recursion():
        return _compile(model, name)


def _compile(model: pyo.ConcreteModel, name: str | None) -> CompiledNLP:
    objectives = list(model.component_data_objects(pyo.Objective, active=True))
    if len(objectives) != 1:
        raise ValueError("the model needs exactly one active objective")
    (objective,) = objectives
    variables = [v for v in model.component_data_objects(pyo.Var) if not v.fixed]
    var_names = [v.name for v in variables]
    n = len(variables)
    x = ca.SX.sym("x", n)
    translate = Translator({id(v): x[i] for i, v in enumerate(variables)})
    sign = 1.0 if objective.sense == pyo.minimize else -1.0
    f = sign * translate(objective.expr)
    constraints = list(model.component_data_objects(pyo.Constraint, active=True))
    raw = [
        RawRow(
            name=con.name,
            body=ca.SX(translate(con.body)),
            lower=-math.inf if con.lower is None else float(pyo.value(con.lower)),
            upper=math.inf if con.upper is None else float(pyo.value(con.upper)),
        )
        for con in constraints
    ]
    lbx = np.array([-math.inf if v.lb is None else float(v.lb) for v in variables])
    ubx = np.array([math.inf if v.ub is None else float(v.ub) for v in variables])
    reduced = presolve(raw, x, lbx, ubx, var_names)
    g = ca.vertcat(*[r.body for r in reduced.rows]) if reduced.rows else ca.SX(0, 1)
    return CompiledNLP(
        name=name or model.name,
        n=n,
        m=len(reduced.rows),
        x0=np.array([v.value if v.value is not None else 0.0 for v in variables], dtype=float),
        lbx=reduced.lbx,
        ubx=reduced.ubx,
        lbg=np.array([r.lower for r in reduced.rows], dtype=float),
        ubg=np.array([r.upper for r in reduced.rows], dtype=float),
        row_names=[r.name for r in reduced.rows],
        var_names=var_names,
        symbolic={"x": x, "f": ca.SX(f), "g": g},
        M=len(constraints),
        source=model,
    )
