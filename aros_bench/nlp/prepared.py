"""An instance built and compiled once — Pyomo model, presolve, evaluation engine — and the
deterministic start set every solver of a sweep shares."""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..models.pyomo_model import ProblemModel, build_model
from ..problem.instance import Instance
from .assembly import Assembly
from .compiled import CompiledNLP
from .engine import compile_instance, instance_assembly
from .poly_form import PolyForm, poly_form


@dataclass
class Prepared:
    """An instance built and compiled once, shared by every solver and start."""

    instance: Instance
    problem: ProblemModel
    nlp: CompiledNLP
    build_s: float
    _assembly: Assembly | None = field(default=None, repr=False)
    assembly_s: float = 0.0  # CPU its building took (s), once built
    _starts: list[np.ndarray] = field(default_factory=list, repr=False)  # start_points, once drawn
    _poly: PolyForm | None = field(default=None, repr=False)

    @property
    def poly(self) -> PolyForm:
        """The instance in the poly form (a Pa only; UserError for a Pb), built once."""
        if self._poly is None:
            self._poly = poly_form(self.instance, self.nlp.var_names)
        return self._poly

    def rows_for(self, form: str) -> int:
        """The rows a solver of this form is handed: the poly NLP's (its lifting rows included) for
        a Pa, else the trig NLP's (a poly row skips a Pb, whose record counts the trig rows)."""
        if form == "poly" and self.instance.part == "a":
            return self.poly.nlp.m
        return self.nlp.m

    def nlp_for(self, form: str, start_free: np.ndarray) -> CompiledNLP:
        """The NLP a solver of this form is handed, from the start `start_free` (the trig form's
        free joints, rad): the trig NLP itself, or the poly NLP from the lifted start."""
        start = np.asarray(start_free, dtype=float).copy()
        if form == "poly":
            return self.poly.starting_at(start)
        return dataclasses.replace(self.nlp, x0=start)

    def free_theta(self, form: str, x: np.ndarray) -> np.ndarray:
        """The free joints (rad) of a point of the NLP nlp_for(form, …) handed out."""
        return self.poly.free_theta(x) if form == "poly" else np.asarray(x, dtype=float)

    @property
    def assembly(self) -> Assembly:
        """The instance on its one-point functions, for NLPs with extra rows (adaptive); built once,
        before a sweep forks its workers."""
        if self._assembly is None:
            began = time.process_time()
            self._assembly = instance_assembly(self.problem)
            self.assembly_s = time.process_time() - began
        return self._assembly


def prepare(instance: Instance) -> Prepared:
    began = time.process_time()
    problem = build_model(instance)
    nlp = compile_instance(problem)
    return Prepared(instance, problem, nlp, time.process_time() - began)


InstanceKey = tuple


def instance_key(instance: Instance) -> InstanceKey:
    """What makes two Instance objects (one unpickled on a Dask worker, say) the same instance."""
    grid = instance.grid
    theta_f = instance.theta_f_rad
    return (
        instance.scene.sha256,
        str(instance.scene.file),
        instance.part,
        (grid.dt, grid.n_steps) if grid else None,
        theta_f.tobytes() if theta_f is not None else None,
    )


_prepared: OrderedDict[InstanceKey, Prepared] = OrderedDict()  # this process's, oldest first


def prepared_for(instance: Instance) -> Prepared:
    """The instance prepared once per process: a local sweep's parent prepares every instance
    before it forks; a Dask worker prepares each instance it meets once (not once per task)."""
    key = instance_key(instance)
    if key not in _prepared:
        _prepared[key] = prepare(instance)
    _prepared.move_to_end(key)
    return _prepared[key]


def known_prepared(instance: Instance) -> Prepared | None:
    """The instance as prepared_for holds it, if it does."""
    return _prepared.get(instance_key(instance))


def remember_prepared(prepared: Prepared) -> None:
    """Let prepared_for hand out this Prepared for its instance (one built by other means)."""
    _prepared[instance_key(prepared.instance)] = prepared


def forget_prepared(keep: int) -> None:
    """Drop all but the `keep` instances used last (a long-lived Dask worker meets many)."""
    while len(_prepared) > keep:
        _prepared.popitem(last=False)


STARTS_AHEAD = 64  # start points drawn at once (Sobol's set-up costs more than 64 points)


def start_points(prepared: Prepared, count: int) -> list[np.ndarray]:
    """Start 0 = the model's start; 1 … K−1 = scrambled Sobol (seed 0) over the free bounds. Drawn
    once per instance and process (a prefix of the sequence is the same however many are drawn),
    so that a worker forked after the parent drew them does not draw them again."""
    if len(prepared._starts) < count:  # drawing is mostly Sobol's set-up: draw ahead (start 0 is x0)
        ahead = 1 if count == 1 else max(count, 2 * len(prepared._starts), STARTS_AHEAD)
        prepared._starts = _draw_starts(prepared, ahead)
    return [start.copy() for start in prepared._starts[:count]]


def _draw_starts(prepared: Prepared, count: int) -> list[np.ndarray]:
    nlp = prepared.nlp
    starts = [nlp.x0.copy()]
    if count > 1:
        from scipy.stats import qmc  # on first use, as compiled.py imports scipy

        sampler = qmc.Sobol(d=nlp.n, scramble=True, seed=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # Sobol prefers powers of two; any prefix is deterministic
            unit = sampler.random(count - 1)
        low = np.where(np.isfinite(nlp.lbx), nlp.lbx, -np.pi)
        high = np.where(np.isfinite(nlp.ubx), nlp.ubx, np.pi)
        starts.extend(low + unit[i] * (high - low) for i in range(count - 1))
    return starts


PERTURBATION_RAD = 1e-7  # half-width of the uniform noise of a perturbed copy of start 0


def perturbed_start(prepared: Prepared, copy: int) -> np.ndarray:
    """Perturbed copy `copy` (1 … P) of start 0: each free variable moved by uniform noise in
    ±1e−7 rad from numpy.random.default_rng(copy), clipped to its bounds — the same point for
    every user (HARNESS.md Additions)."""
    nlp = prepared.nlp
    noise = np.random.default_rng(copy).uniform(-PERTURBATION_RAD, PERTURBATION_RAD, nlp.n)
    return np.clip(nlp.x0 + noise, nlp.lbx, nlp.ubx)


def job_start(prepared: Prepared, start: int, perturbation: int | None) -> np.ndarray:
    """The start point of a solve: start `start` of the set, or perturbed copy of start 0."""
    if perturbation is not None:
        return perturbed_start(prepared, perturbation)
    return start_points(prepared, start + 1)[start]


def full_x(instance: Instance, free: np.ndarray) -> np.ndarray:
    """All 11 joints (rad): the free values in joint order, fixed joints at their values."""
    x = instance.start_rad.copy()
    x[[j - 1 for j in instance.free_joints]] = free
    return x
