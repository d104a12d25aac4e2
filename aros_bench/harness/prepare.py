"""An instance built and compiled once — Pyomo model, presolve, evaluation engine — and the
deterministic start set every solver of a sweep shares."""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from ..models.pyomo_model import ProblemModel, build_model
from ..nlp.assembly import Assembly
from ..nlp.compiled import CompiledNLP
from ..nlp.engine import compile_instance, instance_assembly
from ..problem.instance import Instance


@dataclass
class Prepared:
    """An instance built and compiled once, shared by every solver and start."""

    instance: Instance
    problem: ProblemModel
    nlp: CompiledNLP
    build_s: float
    _assembly: Assembly | None = field(default=None, repr=False)
    assembly_s: float = 0.0  # CPU its building took (s), once built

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


def start_points(prepared: Prepared, count: int) -> list[np.ndarray]:
    """Start 0 = the model's start; 1 … K−1 = scrambled Sobol (seed 0) over the free bounds."""
    nlp = prepared.nlp
    starts = [nlp.x0.copy()]
    if count > 1:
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
