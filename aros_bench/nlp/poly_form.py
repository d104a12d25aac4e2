"""Pa in the poly form (models/lifted.py) made ready for a solver: its compiled NLP, the map
between the trig form's free joints and the lifted variables, and the rows as polynomial data.

A solver of the poly form sees a CompiledNLP like any other, over more variables (θ, their sines
and cosines, the lifted intermediates). The harness hands it a lifted start and reads θ back out
of its answer, so the judgement, the records and the tables work on θ as for every other row.
`PolyRows` (nlp/polynomial.py) gives the same rows as numbers, for solvers that take a model.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pyomo.environ as pyo

from ..errors import UserError
from ..models.lifted import build_poly_model, cos_range, lift_point, sin_range
from ..problem.instance import Instance
from .compiled import CompiledNLP, IncumbentBall, compile_model, cut_above
from .polynomial import PolyRows, polynomial_rows


@dataclass
class PolyForm:
    """A Pa's poly NLP, and how its variables relate to the trig form's free joints."""

    instance: Instance
    nlp: CompiledNLP
    model: pyo.ConcreteModel
    theta_columns: np.ndarray  # column of each free joint (the trig NLP's order) in nlp
    build_s: float
    _rows: PolyRows | None = field(default=None, repr=False)

    def lift(self, free_rad: np.ndarray) -> np.ndarray:
        """Every poly variable, in nlp's order, from the free joints (rad): their sines and
        cosines and each lifted intermediate from its defining row (a consistent point)."""
        theta = self.instance.start_rad.copy()
        theta[[j - 1 for j in self.instance.free_joints]] = np.asarray(free_rad, dtype=float)
        lift_point(self.model, list(theta))
        values = {v.name: v.value for v in self.model.component_data_objects(pyo.Var) if not v.fixed}
        return np.array([float(values[name]) for name in self.nlp.var_names])

    def free_theta(self, x: np.ndarray) -> np.ndarray:
        """The free joints (rad, the trig NLP's order) of a poly point."""
        return np.asarray(x, dtype=float)[self.theta_columns]

    def starting_at(self, free_rad: np.ndarray) -> CompiledNLP:
        """The poly NLP from the lifted start, with its rows as polynomials and, when the scene
        has one, its verified reference posture lifted as the incumbent a solver may take, moved
        onto its rows to 1e−11 (inside_rows): as IPOPT left it, it breaks its active rows by
        1e−8, and Gurobi at a feasibility tolerance of 1e−9 refuses it."""
        reference = self.instance.scene.reference
        incumbent, ball = None, None
        if reference is not None:
            lifted = self.lift(reference.theta_f_rad[[j - 1 for j in self.instance.free_joints]])
            incumbent = inside_rows(self.nlp, lifted)
            ball = self.ball_at(self.nlp.f(incumbent))
        return dataclasses.replace(
            self.nlp, x0=self.lift(free_rad), polynomial=self.rows, incumbent=incumbent, incumbent_ball=ball
        )

    def ball_at(self, objective: float) -> IncumbentBall:
        """The bounds every posture with an objective at most the cut (`objective` + 1e−6 relative,
        compiled.cut_above) meets. The objective is Σ λk (θ0,k − θk)², so such a posture has, for
        each free joint j, λj (θj − θ0,j)² ≤ cut − (the fixed joints' terms): each θj within
        √(that / λj) rad of θ0,j, and its sine and cosine within their ranges over that narrower
        interval. The lifted intermediates keep their bounds (a solver's propagation narrows them
        from these)."""
        cut = cut_above(objective)
        robot = self.instance.scene.robot
        theta0, weights = robot.theta_home_rad, robot.objective_weights
        fixed = sum(weights[j - 1] * (theta0[j - 1] - v) ** 2 for j, v in self.instance.fixed.items())
        room = max(cut - fixed, 0.0)
        lbx, ubx = self.nlp.lbx.copy(), self.nlp.ubx.copy()
        where = {name: k for k, name in enumerate(self.nlp.var_names)}
        for column, joint in zip(self.theta_columns, self.instance.free_joints, strict=True):
            if weights[joint - 1] <= 0:
                continue  # a joint the objective does not weigh is not held near θ0
            radius = math.sqrt(room / weights[joint - 1])
            low = max(lbx[column], theta0[joint - 1] - radius)
            high = min(ubx[column], theta0[joint - 1] + radius)
            lbx[column], ubx[column] = low, high
            for name, bounds in ((f"sin_theta[{joint}]", sin_range), (f"cos_theta[{joint}]", cos_range)):
                lbx[where[name]], ubx[where[name]] = bounds(low, high)
        return IncumbentBall(lbx, ubx, objective)

    @property
    def rows(self) -> PolyRows:
        if self._rows is None:
            angles = self.theta_columns.tolist()
            self._rows = polynomial_rows(self.model, self.nlp.var_names, self.nlp.row_names, angles)
        return self._rows


INSIDE = 1e-10  # how far the incumbent is moved inside each inequality row it touches (the row's units)


def inside_rows(nlp: CompiledNLP, x: np.ndarray, margin: float = INSIDE, steps: int = 6) -> np.ndarray:
    """`x` moved, by Newton steps of least norm, onto every equality row and `margin` inside every
    inequality row it violates or comes within `margin` of: a verified point that holds its rows to
    a local solver's tolerance (IPOPT relaxes bounds by 1e−8) made one that a global solver at a
    feasibility tolerance of 1e−9 accepts. The rows that are redundant (orthonormality) make the
    system rank-deficient but consistent, which least squares takes. x itself when it does not
    converge (to 1e−11 on every row it moves). On a paper Pa it moves θ by at most 1.2e−6 rad and
    the objective by 1.3e−6 relative (to Gurobi's own optimum, 1.0250870 on P1a)."""
    start = np.asarray(x, dtype=float)
    x, equal = start.copy(), nlp.lbg == nlp.ubg
    for _ in range(steps):
        g = nlp.g(x)
        low, high = g < nlp.lbg + margin, g > nlp.ubg - margin
        target = np.where(equal, nlp.lbg, np.where(low, nlp.lbg + margin, nlp.ubg - margin))
        rows = equal | ((low | high) & ~equal)
        residual = (target - g)[rows]
        if np.abs(residual).max(initial=0.0) <= 1e-11:
            return x
        step, *_ = np.linalg.lstsq(nlp.jac_dense(x)[rows], residual, rcond=None)
        x = np.clip(x + step, nlp.lbx, nlp.ubx)
    return start


def poly_form(instance: Instance, trig_names: list[str]) -> PolyForm:
    """The poly form of a Pa; `trig_names` are the trig NLP's free variables (θ's names)."""
    if instance.part != "a":
        raise UserError("the poly form is of Pa only; Pb stays in the trig form")
    began = time.process_time()
    problem = build_poly_model(instance)
    nlp = compile_model(problem.model, f"{instance.name}_poly")
    where = {name: k for k, name in enumerate(nlp.var_names)}
    columns = np.array([where[name] for name in trig_names], dtype=int)
    return PolyForm(instance, nlp, problem.model, columns, time.process_time() - began)
