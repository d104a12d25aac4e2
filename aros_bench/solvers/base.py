"""The solver plugin contract: a small class per solver, everything else is the harness's job.

A plugin maps its solver's own statuses onto a `claim` (what the solver says happened); the
harness then judges the returned point itself (judge/independent.py) and never takes the claim alone.
"""

from __future__ import annotations

import contextlib
import ctypes
import fnmatch
import numbers
import os
import sys
import time
from abc import ABC, abstractmethod
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np

from .options import Option as Option  # a plugin finds the whole contract here
from .options import OptionSpec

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
    bound_trace: list[tuple[float, float | None, float | None]] | None = None  # BoundTrace.points

    def __post_init__(self) -> None:
        self.claim = Claim(self.claim)  # ValueError for anything that is not a claim


class Refused(Exception):
    """Raised by a plugin whose solver will not take this problem at all (a license's size limit, a
    form it does not read): the harness records it as skipped (‡), with the reason as message."""


class BoundTrace:
    """A global solver's progress as (s since its start, primal bound, dual bound) points, thinned
    as they come: a point is kept when the primal bound changes or the relative gap has shrunk by
    GAP_STEP since the last kept one, so that the time to any gap is known to within that factor;
    `close` keeps the last state too."""

    GAP_STEP = 10 ** (1 / 8)  # eight kept points per decade of gap

    def __init__(self) -> None:
        self.points: list[tuple[float, float | None, float | None]] = []
        self._last: tuple[float, float | None, float | None] | None = None

    def add(self, time_s: float, primal: float | None, dual: float | None) -> None:
        point = (float(time_s), primal, dual)
        if not self.points:
            self.points.append(point)
        else:
            _, kept_primal, kept_dual = self.points[-1]
            before, now = relative_gap(kept_primal, kept_dual), relative_gap(primal, dual)
            closer = now is not None and (before is None or now * self.GAP_STEP <= before)
            if primal != kept_primal or closer:
                self.points.append(point)
        self._last = point

    def close(self) -> list[tuple[float, float | None, float | None]]:
        if self._last is not None and (not self.points or self.points[-1] != self._last):
            self.points.append(self._last)
        return self.points


def relative_gap(primal: float | None, dual: float | None) -> float | None:
    """(primal − dual) / |primal| for a minimisation (0 when they meet); None without both bounds.
    One definition for every row (SCIP divides by the smaller of the two, Gurobi by the primal)."""
    if primal is None or dual is None:
        return None
    if primal == dual:
        return 0.0
    return max(primal - dual, 0.0) / max(abs(primal), 1e-10)


BALL = Option(
    "ball",
    default=False,
    doc="with incumbent: search only the joint box of postures at least as good as the incumbent "
    "(the objective's ball around θ0; docs/global.md)",
)


def searched(nlp: CompiledNLP, options: Mapping[str, Any]) -> CompiledNLP:
    """The NLP a global row searches: inside the incumbent's ball with options incumbent and ball
    (a valid narrowing: no posture outside it beats the incumbent), else the whole NLP."""
    if options.get("incumbent") and options.get(BALL.key):
        return nlp.narrowed_to_incumbent()
    return nlp


def whole_bound(nlp: CompiledNLP, dual_bound: float | None) -> float | None:
    """A dual bound as a bound of the whole problem: capped at the incumbent ball's cut. Every
    posture outside the ball has an objective above the cut, so the whole problem's minimum is at
    least min(a bound inside the ball, the cut), whether the search was narrowed or not and even
    were the incumbent not feasible."""
    if dual_bound is None or nlp.incumbent_ball is None:
        return dual_bound
    return min(dual_bound, nlp.incumbent_ball.cut)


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


@dataclass(frozen=True)
class StatusRow:
    """Statuses of the solver that give one claim: exact values, ranges of integers, or strings
    with a * (any run of characters, as in "ITERATION_LIMIT/*")."""

    statuses: tuple[Any, ...]
    claim: Claim
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "claim", Claim(self.claim))

    def matches(self, status: Any) -> bool:
        for pattern in self.statuses:
            if isinstance(pattern, range):
                if isinstance(status, numbers.Integral) and status in pattern:
                    return True
            elif isinstance(pattern, str) and "*" in pattern:
                if isinstance(status, str) and fnmatch.fnmatchcase(status, pattern):
                    return True
            elif status == pattern:  # as a dict lookup would match it
                return True
        return False


@dataclass(frozen=True)
class StatusMap:
    """A plugin's map from its solver's statuses to claims, as data: the first row that matches
    gives the claim, `otherwise` holds for any other status. `notes` say in words what the
    plugin decides beyond the table (a CPU budget found spent, a message's words); the docstring
    and `list solvers --format markdown` render the table and the notes."""

    of: str  # what the statuses are, e.g. "IPOPT return_status"
    rows: tuple[StatusRow, ...]
    otherwise: Claim = Claim.FAILED
    notes: tuple[str, ...] = ()

    @classmethod
    def table(
        cls,
        of: str,
        rows: Iterable[tuple[Any, ...]],
        otherwise: Claim = Claim.FAILED,
        notes: Iterable[str] = (),
    ) -> StatusMap:
        """From (status or tuple of statuses, claim[, note]) rows."""
        made = []
        for statuses, claim, *note in rows:
            many = statuses if isinstance(statuses, tuple) else (statuses,)
            made.append(StatusRow(many, claim, *note))
        return cls(of, tuple(made), Claim(otherwise), tuple(notes))

    def claim(self, status: Any) -> Claim:
        return next((row.claim for row in self.rows if row.matches(status)), self.otherwise)


@dataclass(frozen=True)
class KnownFailure:
    """A conformance check (solvers/checks.py) a plugin is known to fail, with what was measured:
    the check runs and must fail by an assertion (xfail); `strict`: a pass fails too, so that the
    entry is dropped once the plugin conforms; `run=False`: not run at all (it would take the
    machine down)."""

    reason: str
    strict: bool = False
    run: bool = True


class Solver(ABC):
    """A plugin. Besides its methods it declares its facts, which the rest of the harness reads
    from it and nowhere else: its row's place in the tables, the paper's row it stands for, the
    packages a record's provenance lists, its options, its status map and the conformance checks
    it is known to fail (docs/harness.md §8)."""

    name: str
    family: str
    options: OptionSpec = OptionSpec()
    table_order: int | None = None  # its row's place in Tables 1–2 (lowest first); None: after
    # the rows that declare one, alphabetically
    paper_row: str = "—"  # the row of the paper it stands for ("—": none), as docs/harness.md §9 says
    packages: tuple[str, ...] = ()  # distributions whose versions a record's provenance lists
    status_map: StatusMap | None = None
    known_failures: Mapping[str, KnownFailure] = MappingProxyType({})  # check name → what fails
    check_options: Mapping[str, Mapping[str, Any]] = MappingProxyType({})  # check name → options
    form: str = "trig"  # the algebraic form it is handed (docs/global.md): "trig" or "poly" (Pa only)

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


def finite_bounds(values: np.ndarray, big: float = 1e20) -> np.ndarray:
    """±inf as the large number some solvers want instead."""
    return np.clip(values, -big, big)
