"""The solver plugin contract: a small class per solver, everything else is the harness's job.

A plugin maps its solver's own statuses onto a `claim` (what the solver says happened); the
harness then judges the returned point itself (judge/independent.py) and never takes the claim alone.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import math
import os
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import UserError

if TYPE_CHECKING:  # the compiled NLP (casadi, scipy) is the caller's: a solver's module stays light
    from ..nlp.compiled import CompiledNLP

WORKER_ENV = "AROS_BENCH_WORKER"  # set in a solve's worker process (sweep/worker.py), which exits
# without freeing anything: a plugin may leave slow-to-free objects alive there


def in_worker() -> bool:
    return os.environ.get(WORKER_ENV) == "1"


class Claim(StrEnum):
    """What a solver may claim. The harness turns a claim plus its own check into a status."""

    CONVERGED = "converged"  # the solver says: locally optimal
    ACCEPTABLE = "acceptable"  # stopped short of full convergence but content (IPOPT's acceptable level)
    INFEASIBLE = "infeasible"  # the solver says: (locally) infeasible
    ITERATION_LIMIT = "iteration_limit"
    TIME_LIMIT = "time_limit"
    FAILED = "failed"  # any other failure the solver reported


@dataclass
class SolveResult:
    x: np.ndarray | None  # the free variables, as the NLP orders them
    claim: Claim
    solver_status: str  # the solver's own words
    message: str = ""
    iterations: int | None = None
    evaluations: dict[str, int] | None = None  # f, g, jac, hess where reported
    primal_bound: float | None = None
    dual_bound: float | None = None
    gap: float | None = None
    eval_s: float | None = None  # the solver's own statistic of CPU in function evaluations
    lam_g: np.ndarray | None = None  # multipliers of the rows and of the bounds, where reported
    lam_x: np.ndarray | None = None  # (a warm start for a re-solve: CompiledNLP.lam_g0, lam_x0)

    def __post_init__(self) -> None:
        self.claim = Claim(self.claim)  # ValueError for anything that is not a claim


# A solve's time limit is CPU seconds of the solve (its process's, all threads; a subprocess
# solver's own), never wall time: a verdict must not depend on what else runs on the machine.
# A plugin hands it to its solver's own CPU clock where the solver has one, else checks
# time.process_time() in its callbacks (CpuBudget), else the worker's RLIMIT_CPU ends the solve.
CPU_ALLOWANCE_S = 5.0  # RLIMIT_CPU ends a solve at its limit plus this much CPU, or …
CPU_ALLOWANCE_SHARE = 0.1  # … this share of the limit, whichever is more (the margin the wall-clock
# kill used to give): a solver that checks its own CPU clock only between iterations, or between
# the steps of a heuristic, stops on it first and returns its point.
# The wall-clock backstop: a solve that neither finishes nor spends its CPU (it waits, or hangs in a
# sleep) is killed at WALL_MULTIPLE × its limit (the worker adds a grace for its own setup and
# checks: sweep/worker.kill_deadline_s). Under -j 2 on 2 cores with 2 more busy processes (a
# `stress-ng --cpu 2`) a solve gets about half a core, a third when the sweep's parent works too:
# 2–3× its CPU in wall time, so a solve at its CPU limit (60 s, killed at 66 s of CPU) still ends
# there, after about 200 s, not on the 250 s backstop.
WALL_MULTIPLE = 4.0


def cpu_kill_s(limit_s: float) -> float:
    """CPU seconds of a solve after which RLIMIT_CPU (SIGXCPU) ends it: the limit and an allowance."""
    return limit_s + max(CPU_ALLOWANCE_S, CPU_ALLOWANCE_SHARE * limit_s)


def wall_backstop_s(limit_s: float) -> float:
    """Wall seconds after which a solve with this CPU limit is killed whatever its CPU."""
    return WALL_MULTIPLE * limit_s


@dataclass(frozen=True)
class Limits:
    time_s: float = 60.0  # CPU seconds of the solve (see CPU_ALLOWANCE_S above)
    log_path: Path | None = None  # where the solver's own output goes


class CpuBudget:
    """A plugin's own check of its limit, for solvers without a CPU clock of their own: CPU
    seconds of this process since the budget was made, compared in the solver's callbacks."""

    def __init__(self, limit_s: float):
        self.limit_s = limit_s
        self.start = time.process_time()
        self.ran_out = False  # set once the limit was found spent; it stays set

    def spent(self) -> bool:
        """Whether the CPU since the start has passed the limit (then remembered in ran_out)."""
        if not self.ran_out and time.process_time() - self.start > self.limit_s:
            self.ran_out = True
        return self.ran_out


Probe = Callable[[str, Any], str | None]
KIND_NAMES: dict[type, str] = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
_probed: dict[tuple[str, str, str, Any], str | None] = {}  # (solver, key, type, value) → complaint


@dataclass(frozen=True)
class OptionSpec:
    """Options a plugin accepts: `defaults` (recorded with every run), further declared keys
    (`extra`, with their kind in `kinds`), and — when the plugin has a `probe` — any other key the
    solver itself accepts.

    `merge` refuses the first bad override with a UserError of one line that names solver.key, the
    value and the rule broken:
    1. a value is one TOML scalar: true/false, an integer, a float or a string;
    2. a number (an int or a float, not a bool) is finite: no nan, no ±inf;
    3. a declared key takes its kind: its default's, else kinds[key] (int: an integer; float: any
       number; str: a string; bool: true or false);
    4. a declared numeric key is ≥ 0, since every numeric option a built-in plugin declares is a
       count, a limit or a tolerance (checked against each plugin's table). A plugin states an
       exception as bounds[key] = (low, high); the built-in ones: scip.node_limit ≥ −1 (SCIP's −1
       is "no limit") and snopt.scale_option in [0, 2] (SNOPT ignores other values unannounced);
    5. without a probe, a key that is not declared is unknown;
    6. with a probe, every override (declared or not) is also shown to the solver:
       probe(key, value) is None when the solver takes it, else the solver's complaint (an unknown
       key's starts with "unknown option"). Rule 4 does not bind undeclared keys (IPOPT's
       obj_scaling_factor may be negative, SCIP's heuristics/*/freq = −1 turns a heuristic off):
       their range is the solver's to judge. A probe runs in the parent before the first solve,
       prints nothing to the terminal (solver_output_to), and is asked once per (solver, key,
       value) in a process. A probe that raises ImportError (the solver is not installed here)
       lets the declared keys through on rules 1–4 and refuses the others as unchecked.
    """

    defaults: dict[str, Any] = field(default_factory=dict)
    extra: frozenset[str] = frozenset()
    kinds: dict[str, type] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    probe: Probe | None = field(default=None, compare=False)

    def declared(self) -> set[str]:
        return set(self.defaults) | set(self.extra) | set(self.kinds)

    def merge(self, solver: str, overrides: dict[str, Any]) -> dict[str, Any]:
        declared = self.declared()
        for key, value in overrides.items():
            if key not in declared and self.probe is None:
                known = ", ".join(sorted(declared)) or "none"
                raise UserError(f"unknown option {solver}.{key}; {solver} accepts: {known}")
            problem = value_problem(value)
            if problem is None and key in declared:
                problem = self._declared_problem(key, value)
            if problem is None:
                problem = self._probed(solver, key, value, key in declared)
            if problem is not None:
                raise option_error(solver, key, value, problem)
        return {**self.defaults, **overrides}

    def _declared_problem(self, key: str, value: Any) -> str | None:
        kind = type(self.defaults[key]) if key in self.defaults else self.kinds.get(key)
        if kind is not None and not fits(kind, value):
            return f"takes {KIND_NAMES.get(kind, kind.__name__)}"
        if is_number(value):
            low, high = self.bounds.get(key, (0, math.inf))
            if not low <= value <= high:
                if key not in self.bounds:
                    return "must be >= 0 (a count, a limit or a tolerance)"
                return f"must be >= {low:g}" if high == math.inf else f"must be in [{low:g}, {high:g}]"
        return None

    def _probed(self, solver: str, key: str, value: Any, declared: bool) -> str | None:
        if self.probe is None:
            return None
        token = (solver, key, type(value).__name__, value)
        if token not in _probed:
            try:
                _probed[token] = self.probe(key, value)
            except ImportError as error:  # the solver is not installed here: nothing to ask
                return None if declared else f"cannot be checked, {solver} is not usable here ({error})"
            except Exception as error:  # a probe's own failure is still one line, not a traceback
                return f"{solver} could not check it ({type(error).__name__}: {error})"
        return _probed[token]


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def fits(kind: type, value: Any) -> bool:
    """Whether a value is of a kind: an int is no bool; a float kind takes any number."""
    if kind is bool or isinstance(value, bool):
        return kind is bool and isinstance(value, bool)
    if kind is float:
        return is_number(value)
    return isinstance(value, kind)


def value_problem(value: Any) -> str | None:
    """Rules 1 and 2 of OptionSpec, for any option of any plugin (AnyOptions too)."""
    if not isinstance(value, bool | int | float | str):
        return "must be one value: true/false, a number or a string"
    if isinstance(value, float) and not math.isfinite(value):
        return "must be a finite number"
    return None


def option_error(solver: str, key: str, value: Any, problem: str) -> UserError:
    """The one line for a refused option: solver.key, the value, what is wrong (squeezed to a line)."""
    shown = (
        repr(value) if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else value
    )
    text = " ".join(problem.split())
    return UserError(f"option {solver}.{key} = {shown}: {text[:400]}")


class Solver(ABC):
    name: str
    family: str
    options: OptionSpec = OptionSpec()

    @abstractmethod
    def available(self) -> tuple[bool, str]:
        """(True, "") when it can run here, else (False, why not)."""

    @abstractmethod
    def version(self) -> str | None: ...

    def prepare(self, nlp: CompiledNLP) -> float:
        """Work that depends on the problem alone (not on options or limits), cached by the nlp so
        it is paid once per instance and start: a sweep calls it in the parent before forking.
        Returns the CPU seconds it cost when it was paid, now or earlier (booked under build_s)."""
        return 0.0

    def setup(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> None:
        """Work that is not solving and depends on the options (building a solver object), done
        before the timed solve of the same nlp; the harness books it under build_s, not cpu_s."""
        return None

    @abstractmethod
    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        """Solve from nlp.x0; `options` are already merged with the defaults."""


@contextlib.contextmanager
def solver_output_to(path: Path | None) -> Iterator[None]:
    """Send everything written to stdout/stderr — Python's and C's — to a log file."""
    if path is None:
        path = Path(os.devnull)
    sys.stdout.flush()
    sys.stderr.flush()
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    saved = os.dup(1), os.dup(2)
    try:
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        with (
            open(fd, "w", closefd=False) as log,
            contextlib.redirect_stdout(log),
            contextlib.redirect_stderr(log),
        ):
            yield
            log.flush()
    finally:
        with contextlib.suppress(Exception):
            ctypes.CDLL(None).fflush(None)
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for descriptor in (*saved, fd):
            os.close(descriptor)


def importable(module: str, hint: str = "") -> tuple[bool, str]:
    """available() for a plugin whose solver is a Python module: (True, "") or (False, why not)."""
    try:
        importlib.import_module(module)
    except Exception as error:  # an ImportError, or a broken binary that fails as it loads
        return False, f"{module} is not importable: {error}{hint}"
    return True, ""


def finite_bounds(values: np.ndarray, big: float = 1e20) -> np.ndarray:
    """±inf as the large number some solvers want instead."""
    return np.clip(values, -big, big)
