"""A Pb laid out on its one-point functions (nlp/instant_rows.py): the grid's rows presolved once
(`assembly`), then assembled into an NLP with the rows of the grid, the tail and any extra rows at
instants of their own (`assemble`; the adaptive working set). The same reduced NLP as the flat
path: same rows, bounds and order.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
import pyomo.environ as pyo

from ..models import rows
from ..models.pyomo_model import ProblemModel
from .compiled import Bound, Callbacks, CompiledNLP, Expressions
from .instant_rows import PointShape, fixed_inputs, instants
from .presolve import RawRow, RowFacts, decide, symbolic_facts

SHARED_INPUTS = [0, 1, 2, 4, 5]  # θb, θ0, θf, objects, clearance: the same at every instant
SCAN_BUCKET = 64  # scans pad their instants to a multiple of this


@dataclass(frozen=True)
class CompiledPoint:
    shape: PointShape
    rows: ca.Function
    jac: ca.Function
    hess: ca.Function


@dataclass(frozen=True)
class _Layout:
    """Where each of the model's rows comes from: instant t (0-based) and point row r, or the tail."""

    n_instants: int
    n_rows: int  # per instant
    n_limit: int  # joint-limit rows per instant (they come first, for every instant)

    def full_index(self) -> np.ndarray:
        """For each mapped entry L = t·R + r, its position among the model's rows."""
        t, r = np.divmod(np.arange(self.n_instants * self.n_rows), self.n_rows)
        limit = r < self.n_limit
        clear_rows = self.n_rows - self.n_limit
        return np.where(
            limit, t * self.n_limit + r, self.n_instants * self.n_limit + t * clear_rows + r - self.n_limit
        )


def _bound(value: float | None, infinite: float) -> float:
    return infinite if value is None else float(value)


@dataclass(frozen=True)
class Extra:
    """Rows beyond the grid's (the adaptive working set): each is point row `row` at instant `tau`,
    imposed as lower ≤ row ≤ upper and named `name`."""

    tau: float
    row: int
    lower: float
    upper: float
    name: str


class _Mapped(Bound):
    """The one-point rows mapped over K instants, called through preallocated buffers (casadi's
    DM conversions cost more than the evaluation at the sizes a scan uses); the shared inputs
    (θb, θ0, θf, objects, clearance) are set only when they change."""

    def __init__(self, fn: ca.Function, k: int):
        super().__init__(fn.map(k))
        self.k = k
        self.fixed: list[np.ndarray] | None = None

    def __call__(self, fixed: list[np.ndarray], at: np.ndarray) -> np.ndarray:
        if fixed is not self.fixed:  # a new θb (one scan calls many times with the same)
            for slot, value in zip(SHARED_INPUTS, fixed, strict=True):
                self.inputs[slot][:] = np.tile(value, self.k)
            self.fixed = fixed
        self.inputs[3][:] = at.ravel(order="F")
        self.run()
        return self.output


@dataclass
class Assembly:
    """A Pb instance laid out on the one-point functions, its grid's rows presolved: what every NLP
    of the instance (the grid's alone, or with extra rows) is assembled from."""

    problem: ProblemModel
    compiled: CompiledPoint
    engine: str
    taus: np.ndarray
    layout: _Layout
    shared_after: list
    theta0: np.ndarray
    theta_f: np.ndarray
    free: list[int]
    start: np.ndarray
    fixed_part: np.ndarray
    xs: ca.SX
    tail_body: ca.SX
    point_kept: np.ndarray  # mapped entries kept, in the model's order
    tail_kept: list[int]
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    row_names: list[str]
    var_names: list[str]
    M: int
    scanners: dict[int, _Mapped] = field(default_factory=dict, repr=False)  # by padded size


def assembly(problem: ProblemModel, compiled: CompiledPoint, engine: str = "c") -> Assembly:
    """The grid's rows of a Pb, presolved, on the one-point functions `compiled` (the compiled
    library, engine "c", or the SX functions themselves, engine "sx")."""
    instance, model = problem.instance, problem.model
    shape = compiled.shape
    grid = instance.bounce_grid
    taus = grid.interior_taus
    layout = _Layout(len(taus), shape.n_rows, shape.n_limit_rows)
    theta0, theta_f, objects, clearance = fixed_inputs(instance)
    shared_after = [ca.DM(objects), ca.DM(clearance)]
    at = ca.DM(instants(taus))

    variables = [v for v in model.component_data_objects(pyo.Var) if not v.fixed]
    free = [j - 1 for j in instance.free_joints]
    n = len(free)
    start = np.asarray(instance.start_rad, dtype=float)
    fixed_part = start.copy()
    fixed_part[free] = 0.0
    shared = (ca.DM(theta0), ca.DM(theta_f), at, *shared_after)
    rows_map = compiled.rows.map("rows_map", "serial", layout.n_instants, SHARED_INPUTS, [])
    jac_map = compiled.jac.map("jac_map", "serial", layout.n_instants, SHARED_INPUTS, [])

    # the tail rows (coupling, bounds of θb) in x, as the flat path would write them
    constraints = list(model.component_data_objects(pyo.Constraint, active=True))
    n_points = layout.n_instants * layout.n_rows
    xs = ca.SX.sym("x", n)
    theta_sx = [xs[free.index(j)] if j in free else float(start[j]) for j in range(len(start))]
    tail_rows = rows.bounce_tail_rows(instance, theta_sx)
    if len(constraints) != n_points + len(tail_rows):
        raise AssertionError(
            f"the engine lays out {n_points + len(tail_rows)} rows, the model has {len(constraints)}"
        )
    tail = [
        RawRow(
            constraints[n_points + k].name,
            ca.SX(r.body),
            _bound(r.lower, -math.inf),
            _bound(r.upper, math.inf),
        )
        for k, r in enumerate(tail_rows)
    ]

    # presolve, from the point rows at x = 0 and the tail's symbols
    zero_theta = ca.DM(fixed_part)
    values0 = np.asarray(rows_map(zero_theta, *shared)).ravel(order="F")
    slopes0 = np.asarray(ca.densify(jac_map(zero_theta, *shared)))
    full = layout.full_index()
    order = np.argsort(full)  # mapped entries in the model's order
    free_of = {j: i for i, j in enumerate(free)}
    depends, linear = shape.depends, shape.linear
    facts: list[RowFacts] = []

    def name(e: int) -> str:
        return str(constraints[int(full[e])].name)

    def value(e: int) -> float:
        return float(values0[e])

    def slope(e: int, joint: int) -> float:
        return float(slopes0[joint, e])

    for entry in order:
        r = int(entry % layout.n_rows)
        joints = [j for j in depends[r] if j in free_of]
        lower, upper = shape.bounds[r]
        facts.append(
            RowFacts(
                name=functools.partial(name, int(entry)),
                lower=_bound(lower, -math.inf),
                upper=_bound(upper, math.inf),
                columns=[free_of[j] for j in joints],
                linear=bool(linear[r]),
                value=functools.partial(value, int(entry)),
                slope=functools.partial(slope, int(entry), joints[0] if joints else 0),
            )
        )
    facts.extend(symbolic_facts(tail, xs))
    lbx = np.array([-math.inf if v.lb is None else float(v.lb) for v in variables])
    ubx = np.array([math.inf if v.ub is None else float(v.ub) for v in variables])
    kept, lbx, ubx = decide(facts, lbx, ubx, [v.name for v in variables])
    return Assembly(
        problem=problem,
        compiled=compiled,
        engine=engine,
        taus=taus,
        layout=layout,
        shared_after=shared_after,
        theta0=theta0,
        theta_f=theta_f,
        free=free,
        start=start,
        fixed_part=fixed_part,
        xs=xs,
        tail_body=ca.vertcat(*[r.body for r in tail]),
        point_kept=np.array([order[i] for i in kept if i < n_points], dtype=int),
        tail_kept=[i - n_points for i in kept if i >= n_points],
        lbx=lbx,
        ubx=ubx,
        lbg=np.array([facts[i].lower for i in kept], dtype=float),
        ubg=np.array([facts[i].upper for i in kept], dtype=float),
        row_names=[constraints[i].name for i in kept],
        var_names=[v.name for v in variables],
        M=len(facts),
    )


def assemble(
    base: Assembly, extra: list[Extra], make_source: Callable[[], pyo.ConcreteModel] | None = None
) -> CompiledNLP:
    """The NLP of the grid's kept rows, the tail's and then the extra rows (at their own instants)."""
    instance = base.problem.instance
    compiled, layout, free = base.compiled, base.layout, base.free
    n = len(free)
    extra_taus = sorted({e.tau for e in extra})
    slot = {tau: layout.n_instants + i for i, tau in enumerate(extra_taus)}
    n_instants = layout.n_instants + len(extra_taus)
    taus = np.concatenate([base.taus, np.array(extra_taus, dtype=float)])
    shared = (ca.DM(base.theta0), ca.DM(base.theta_f), ca.DM(instants(taus)), *base.shared_after)

    def mapped(fn: ca.Function, reduce: list[int]) -> ca.Function:
        return fn.map(f"{fn.name()}_map", "serial", n_instants, SHARED_INPUTS, reduce)

    rows_map, jac_map, hess_map = (
        mapped(compiled.rows, []),
        mapped(compiled.jac, []),
        mapped(compiled.hess, [0]),
    )
    placement = ca.DM.zeros(len(base.fixed_part), n)
    for i, j in enumerate(free):
        placement[j, i] = 1.0
    x = ca.MX.sym("x", n)
    theta_b = ca.mtimes(placement, x) + ca.DM(base.fixed_part)
    extra_entries = [slot[e.tau] * layout.n_rows + e.row for e in extra]
    entries = [*base.point_kept.tolist(), *extra_entries]  # mapped entries, as they appear in g
    n_base, n_tail = len(base.point_kept), len(base.tail_kept)
    m = n_base + n_tail + len(extra)
    lam_slots = [*range(n_base), *range(n_base + n_tail, m)]

    xs, tail_kept = base.xs, base.tail_kept
    body = ca.vec(rows_map(theta_b, *shared))
    tail_fn = ca.Function("tail", [xs], [base.tail_body])
    points_g = body[entries]
    g = ca.vertcat(points_g[:n_base], tail_fn(x)[tail_kept], points_g[n_base:])
    jac_t = jac_map(theta_b, *shared)[free, entries]
    tail_jac = ca.Function("tail_jac", [xs], [ca.jacobian(base.tail_body, xs)])(x)[tail_kept, :]
    jac_points = jac_t.T
    jac = ca.vertcat(jac_points[:n_base, :], tail_jac, jac_points[n_base:, :])

    sigma, lam = ca.MX.sym("sigma"), ca.MX.sym("lam", m)
    n_points = n_instants * layout.n_rows
    scatter = ca.DM(ca.Sparsity.triplet(n_points, m, entries, lam_slots), 1.0)
    lam_points = ca.reshape(ca.mtimes(scatter, lam), layout.n_rows, n_instants)
    hess_points = hess_map(theta_b, *shared[:3], *base.shared_after, lam_points)
    lam_tail_sx = ca.SX.sym("lam_tail", n_tail)
    tail_lagrangian = ca.dot(lam_tail_sx, base.tail_body[tail_kept]) if tail_kept else ca.SX(0)
    tail_hess = ca.Function("tail_hess", [xs, lam_tail_sx], [ca.tril(ca.hessian(tail_lagrangian, xs)[0])])
    f = ca.sumsqr(ca.DM(base.theta0) - theta_b)
    hess = ca.tril(
        hess_points[free, free] + tail_hess(x, lam[n_base : n_base + n_tail]) + ca.hessian(sigma * f, x)[0]
    )
    expressions = Expressions(x, f, g, ca.gradient(f, x), jac, hess, sigma, lam)
    return CompiledNLP(
        name=instance.name,
        n=n,
        m=m,
        x0=base.start[free].copy(),
        lbx=base.lbx.copy(),
        ubx=base.ubx.copy(),
        lbg=np.concatenate([base.lbg, [e.lower for e in extra]]),
        ubg=np.concatenate([base.ubg, [e.upper for e in extra]]),
        row_names=[*base.row_names, *(e.name for e in extra)],
        var_names=list(base.var_names),
        callbacks=Callbacks(expressions, base.engine),
        M=base.M + len(extra),
        source=base.problem.model if make_source is None else None,
        make_source=make_source,
    )


def grid_rows(base: Assembly, theta_b: np.ndarray) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """Pb's rows at θb as functions of τ (models/margins.Evaluate), by the one-point functions:
    (margins objects × spheres × len(τ), joint slacks 2 × joints × len(τ))."""
    shape = base.compiled.shape
    theta_b = np.asarray(theta_b, dtype=float)
    lows = np.array([shape.bounds[r][0] for r in range(0, shape.n_limit_rows, 2)], dtype=float)
    highs = np.array([shape.bounds[r][1] for r in range(1, shape.n_limit_rows, 2)], dtype=float)
    fixed = [
        theta_b,
        base.theta0,
        base.theta_f,
        *(np.asarray(v, dtype=float).ravel() for v in base.shared_after),
    ]

    def evaluate(taus: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        taus = np.asarray(taus, dtype=float)
        size = -(-taus.size // SCAN_BUCKET) * SCAN_BUCKET  # a few map sizes serve every call
        if size not in base.scanners:
            base.scanners[size] = _Mapped(base.compiled.rows, size)
        padded = np.concatenate([taus, np.full(size - taus.size, 0.5)])
        out = base.scanners[size](fixed, instants(padded)).reshape(shape.n_rows, -1, order="F")
        out = out[:, : taus.size]
        limits = out[: shape.n_limit_rows]
        slacks = np.array([limits[0::2] - lows[:, None], highs[:, None] - limits[1::2]])
        margins = out[shape.n_limit_rows :].reshape(shape.n_objects, shape.n_spheres, -1)
        return margins, slacks

    return evaluate
