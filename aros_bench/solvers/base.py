"""The solver plugin contract: a small class per solver, everything else is the harness's job.

A plugin maps its solver's own statuses onto a `claim` (what the solver says happened); the
harness then judges the returned point itself (harness/verify.py) and never takes the claim alone.
"""

from __future__ import annotations

import contextlib
import ctypes
import importlib
import os
import sys
from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import UserError
from ..nlp.compiled import CompiledNLP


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

    def __post_init__(self) -> None:
        self.claim = Claim(self.claim)  # ValueError for anything that is not a claim


@dataclass(frozen=True)
class Limits:
    time_s: float = 60.0
    log_path: Path | None = None  # where the solver's own output goes


@dataclass(frozen=True)
class OptionSpec:
    """Options a plugin accepts: defaults (recorded with every run) and further known keys."""

    defaults: dict[str, Any] = field(default_factory=dict)
    extra: frozenset[str] = frozenset()

    def merge(self, solver: str, overrides: dict[str, Any]) -> dict[str, Any]:
        known = set(self.defaults) | set(self.extra)
        for key in overrides:
            if key not in known:
                raise UserError(
                    f"unknown option {solver}.{key}; {solver} accepts: {', '.join(sorted(known)) or 'none'}"
                )
        for key, value in overrides.items():
            if key in self.defaults and not _same_kind(self.defaults[key], value):
                expected = type(self.defaults[key]).__name__
                raise UserError(f"option {solver}.{key} takes a {expected}, got {value!r}")
        return {**self.defaults, **overrides}


def _same_kind(default: Any, value: Any) -> bool:
    """An override must be of its default's kind (an int where an int is, a number where a float is)."""
    if isinstance(default, bool) or isinstance(value, bool):
        return isinstance(default, bool) and isinstance(value, bool)
    if isinstance(default, int):
        return isinstance(value, int)
    if isinstance(default, float):
        return isinstance(value, int | float)
    return isinstance(value, type(default))


class Solver(ABC):
    name: str
    family: str
    options: OptionSpec = OptionSpec()

    @abstractmethod
    def available(self) -> tuple[bool, str]:
        """(True, "") when it can run here, else (False, why not)."""

    @abstractmethod
    def version(self) -> str | None: ...

    def setup(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> None:
        """Work that is not solving (generating derivative code, writing the .nl), done before the
        timed solve of the same nlp; the harness books it under build_s, not cpu_s."""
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
