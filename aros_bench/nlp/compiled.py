"""The compiled NLP: the only thing solvers see.

    min f(x)  s.t.  lbg ≤ g(x) ≤ ubg,  lbx ≤ x ≤ ubx

built once per instance, with casadi as the evaluation engine: either the flat SX translation of
the Pyomo model (engine "sx") or Pb's compiled one-point functions (engine "c", nlp/engine.py).
Solvers get numeric callbacks (f, ∇f, g, sparse Jacobian, sparse lower-triangle Lagrangian
Hessian, or their nonzeros alone) and, for casadi-based solvers, the same functions as casadi
Functions, so no solver generates derivatives of its own.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ..models.export import NL_OPTIONS
from ..models.pyomo_model import deep_recursion
from .presolve import RawRow, presolve

if TYPE_CHECKING:
    from scipy import sparse

    from .polynomial import PolyRows
from .to_casadi import Translator


@dataclass
class Expressions:
    """An NLP as casadi expressions (SX or MX) of x; σ and λ weight the Lagrangian Hessian."""

    x: Any
    f: Any
    g: Any
    grad: Any
    jac: Any  # m × n
    hess: Any  # lower triangle of ∇²(σ f + λᵀ g), n × n
    sigma: Any
    lam: Any

    @classmethod
    def of(cls, x: ca.SX, f: ca.SX, g: ca.SX) -> Expressions:
        """Derivatives by casadi's AD of a flat SX problem."""
        sigma, lam = ca.SX.sym("sigma"), ca.SX.sym("lam", g.numel())
        lagrangian = sigma * f + (ca.dot(lam, g) if g.numel() else 0)
        hess = ca.tril(ca.hessian(lagrangian, x)[0])
        return cls(x, f, g, ca.gradient(f, x), ca.jacobian(g, x), hess, sigma, lam)


class EvalClock:
    """CPU spent inside our callbacks (process time, s) and how many calls."""

    def __init__(self) -> None:
        self.cpu_s = 0.0
        self.calls = 0

    def reset(self) -> None:
        self.cpu_s, self.calls = 0.0, 0

    def spent(self, solver_own_s: float | None) -> float | None:
        """CPU s a solve spent evaluating the problem: the solver's own statistic when it keeps one,
        else this clock; None when the solver never called us (a .nl file, a subprocess)."""
        if solver_own_s is not None:
            return solver_own_s
        return self.cpu_s if self.calls else None


class Bound:
    """A casadi Function wired to preallocated arrays: write `inputs`, call `run()`, read `output`
    (no per-call conversion)."""

    def __init__(self, fn: ca.Function):
        self.fn = fn
        self.inputs = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.output = np.zeros(fn.nnz_out(0))
        self.buffer, self.run = fn.buffer()
        # casadi's binding takes the size from the buffer itself (its type stubs say otherwise)
        for i, array in enumerate(self.inputs):
            self.buffer.set_arg(i, array.data)  # type: ignore[call-arg]
        self.buffer.set_res(0, self.output.data)  # type: ignore[call-arg]


class Buffered(Bound):
    """One casadi Function called through preallocated arrays, each call timed on the clock."""

    def __init__(self, fn: ca.Function, clock: EvalClock):
        super().__init__(fn)
        self.clock = clock

    def __call__(self, *args: Any) -> np.ndarray:
        # the calling thread's CPU: exact, where the process clock turns tick-coarse (3–4 ms steps)
        # while a worker's RLIMIT_CPU is armed (judge/cpu_limit.py)
        began = time.thread_time()
        for array, value in zip(self.inputs, args, strict=True):
            array[:] = value
        self.run()
        out = self.output.copy()
        self.clock.cpu_s += time.thread_time() - began
        self.clock.calls += 1
        return out


class Callbacks:
    """The numeric functions of an NLP and the casadi Functions a casadi solver takes."""

    def __init__(self, e: Expressions, engine: str):
        self.engine = engine
        self.clock = EvalClock()
        x = e.x
        self.functions = {
            "f": ca.Function("f", [x], [e.f]),
            "grad": ca.Function("grad_f", [x], [e.grad]),
            "g": ca.Function("g", [x], [e.g]),
            "jac": ca.Function("jac_g", [x], [e.jac]),
            "hess": ca.Function("hess_l", [x, e.sigma, e.lam], [e.hess]),
        }
        self.buffered = {key: Buffered(fn, self.clock) for key, fn in self.functions.items()}
        self._patterns: dict[str, tuple[np.ndarray, np.ndarray, tuple[int, int]]] = {}
        p = type(x).sym("p", 0)
        sigma, lam = e.sigma, e.lam
        self.solver_functions = {
            "nlp": ca.Function("nlp", [x, p], [e.f, e.g], ["x", "p"], ["f", "g"]),
            "grad_f": ca.Function("grad_f", [x, p], [e.f, e.grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("jac_g", [x, p], [e.g, e.jac], ["x", "p"], ["g", "jac_g_x"]),
            "hess_lag": ca.Function(
                "hess_lag", [x, p, sigma, lam], [e.hess.T], ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"]
            ),
        }

    def pattern(self, key: str) -> tuple[np.ndarray, np.ndarray, tuple[int, int]]:
        """(colind, row, shape) of a matrix output, in CSC form."""
        if key not in self._patterns:
            sp = self.functions[key].sparsity_out(0)
            colind, row = np.asarray(sp.colind(), dtype=np.int32), np.asarray(sp.row(), dtype=np.int32)
            self._patterns[key] = (colind, row, (sp.size1(), sp.size2()))
        return self._patterns[key]


CUT_SLACK = 1e-6  # relative: the cut above the incumbent's objective, so the incumbent stays inside


def cut_above(objective: float) -> float:
    """The objective an incumbent ball is drawn at: `objective` plus CUT_SLACK relative."""
    return objective + CUT_SLACK * max(1.0, abs(objective))


@dataclass(frozen=True)
class IncumbentBall:
    """Bounds (lbx, ubx) that every point at least as good as the incumbent meets, and the
    incumbent's objective: a solver may search inside them, and its dual bound there bounds the
    whole problem once capped at the cut (a point outside them has an objective above it)."""

    lbx: np.ndarray
    ubx: np.ndarray
    objective: float  # the incumbent's

    @property
    def cut(self) -> float:
        return cut_above(self.objective)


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
    callbacks: Callbacks = field(repr=False)
    M: int  # rows of the model before presolve
    source: pyo.ConcreteModel | None = field(default=None, repr=False)
    make_source: Callable[[], pyo.ConcreteModel] | None = field(default=None, repr=False)  # built when needed
    lam_g0: np.ndarray | None = None  # multipliers to warm-start from (a re-solve with rows added),
    lam_x0: np.ndarray | None = None  # for solvers that take them; None: a cold start
    polynomial: PolyRows | None = field(default=None, repr=False)  # the rows as data (poly form only)
    incumbent: np.ndarray | None = None  # a verified feasible point known before the solve, if any
    incumbent_ball: IncumbentBall | None = None  # bounds no better point leaves (set with incumbent)
    _nl_files: dict[bytes, tuple[tempfile.TemporaryDirectory[str], float]] = field(
        default_factory=dict, repr=False
    )  # shared by copies that differ only in x0 (dataclasses.replace passes it on)

    @property
    def engine(self) -> str:
        """ "c" (compiled one-point functions) or "sx" (flat casadi SX)."""
        return self.callbacks.engine

    @property
    def clock(self) -> EvalClock:
        return self.callbacks.clock

    # --- the same reduced problem as an AMPL .nl, for solvers that read files ----------------
    def write_nl(self, path: Path) -> Path:
        """Write the reduced problem (rows = m, bounds = lbx/ubx, start = x0) with .row/.col names."""
        if self.source is None and self.make_source is not None:
            self.source = self.make_source()
        if self.source is None:
            raise ValueError("this NLP was not compiled from a Pyomo model")
        with deep_recursion():
            self._write_reduced_nl(self.source, Path(path))
        return Path(path)

    def narrowed_to_incumbent(self) -> CompiledNLP:
        """This NLP inside its incumbent ball's bounds (itself without a ball)."""
        if self.incumbent_ball is None:
            return self
        ball = self.incumbent_ball
        return dataclasses.replace(self, lbx=ball.lbx.copy(), ubx=ball.ubx.copy())

    def nl_folder(self) -> tuple[Path, float]:
        """(folder holding problem.nl/.row/.col for this x0 and these bounds, CPU s its writing
        cost): written once per start, bounds and process and shared, so treat the folder as
        read-only. Forked workers inherit what the parent wrote."""
        key = self.x0.tobytes() + self.lbx.tobytes() + self.ubx.tobytes()
        if key not in self._nl_files:
            began = time.process_time()
            folder = tempfile.TemporaryDirectory(prefix="aros-nl-")
            self.write_nl(Path(folder.name) / "problem.nl")
            self._nl_files[key] = (folder, time.process_time() - began)
        folder, cost_s = self._nl_files[key]
        return Path(folder.name), cost_s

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

    # --- for casadi-based solvers ------------------------------------------------------------
    def casadi_problem(self) -> tuple[ca.Function, dict[str, ca.Function]]:
        """(nlp, options): `ca.nlpsol(name, plugin, nlp, {**options, …})` uses our derivatives."""
        functions = self.callbacks.solver_functions
        return functions["nlp"], {key: functions[key] for key in ("grad_f", "jac_g", "hess_lag")}

    # --- numeric callbacks --------------------------------------------------------------------
    def f(self, x: np.ndarray) -> float:
        return float(self.callbacks.buffered["f"](x)[0])

    def grad(self, x: np.ndarray) -> np.ndarray:
        return self.callbacks.buffered["grad"](x)

    def g(self, x: np.ndarray) -> np.ndarray:
        return self.callbacks.buffered["g"](x)

    def jac_values(self, x: np.ndarray) -> np.ndarray:
        """The Jacobian's nonzeros, in the order of `jac_structure`."""
        return self.callbacks.buffered["jac"](x)

    def jac(self, x: np.ndarray) -> sparse.csc_matrix:
        """Jacobian of g, m × n, with the structural sparsity of the model."""
        return self._matrix("jac", self.jac_values(x))

    def jac_dense(self, x: np.ndarray) -> np.ndarray:
        """The Jacobian as a new dense m × n array, filled from its nonzeros (no sparse matrix is
        built), for solvers that take dense arrays (nlopt, SLSQP, Drake's AutoDiffXd)."""
        colind, row, shape = self.callbacks.pattern("jac")
        dense = np.zeros(shape)
        dense[row, np.repeat(np.arange(shape[1]), np.diff(colind))] = self.jac_values(x)
        return dense

    @property
    def jac_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return _structure(self.callbacks.functions["jac"].sparsity_out(0))

    def hess_values(self, x: np.ndarray, obj_factor: float, lam: np.ndarray) -> np.ndarray:
        """The lower-triangle Hessian's nonzeros, in the order of `hess_structure`."""
        return self.callbacks.buffered["hess"](x, obj_factor, lam if self.m else np.zeros(0))

    def hess(self, x: np.ndarray, obj_factor: float, lam: np.ndarray) -> sparse.csc_matrix:
        """Lower triangle of ∇²(σ f + λᵀ g), n × n."""
        return self._matrix("hess", self.hess_values(x, obj_factor, lam))

    @property
    def hess_structure(self) -> tuple[np.ndarray, np.ndarray]:
        return _structure(self.callbacks.functions["hess"].sparsity_out(0))

    def _matrix(self, key: str, values: np.ndarray) -> sparse.csc_matrix:
        # scipy on first use: imported beside Pyomo, scipy costs ~0.9 s of CPU (Pyomo's hook on
        # it imports scipy.stats), which a process whose solver takes no sparse matrix never pays
        from scipy import sparse

        colind, row, shape = self.callbacks.pattern(key)
        return sparse.csc_matrix((values, row, colind), shape=shape)

    @property
    def equality(self) -> np.ndarray:
        return self.lbg == self.ubg


def _structure(sp: ca.Sparsity) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = sp.get_triplet()
    return np.asarray(rows, dtype=int), np.asarray(cols, dtype=int)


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
        callbacks=Callbacks(Expressions.of(x, ca.SX(f), g), "sx"),
        M=len(constraints),
        source=model,
    )
