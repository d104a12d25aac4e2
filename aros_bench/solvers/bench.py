"""What the conformance checks (checks.py) are given besides a plugin: a `Bench`. This one has
HS071, built here; a bench that knows the harness (judge/plugin_bench.HarnessBench) adds a real
problem solved, judged and recorded, a problem too large for a tight limit and the harness's
statuses, which a solver plugin may not import."""

from __future__ import annotations

import contextlib
import ctypes
import os
import sys
import tempfile
import unittest
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .base import Claim

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

HS071_F_STAR = 17.0140173


@dataclass(frozen=True)
class Ran:
    """One solve the harness judged and recorded (a record's fields the checks read)."""

    status: str
    message: str | None
    solver_status: str | None
    options: dict[str, Any]
    solver_version: str | None
    log: Path | None  # the log file the harness named (None without a log folder)


class Bench:
    """What the checks are given besides a plugin: HS071, built here; and, from a bench that knows
    the harness, a real problem solved, judged and recorded (`solve`), a problem too large for a
    tight limit (`large`), the harness's statuses and its verdict on a claim (`judge`)."""

    statuses: frozenset[str] = frozenset()  # every status a record may have
    not_run: frozenset[str] = frozenset()  # the statuses of a solve in which the plugin never ran
    time_limit_status = "time_limit"

    def __init__(self) -> None:
        self.logged: dict[str, tuple[Ran, str, str]] = {}  # plugin → its logged solve, what it printed
        self.scratch = tempfile.TemporaryDirectory(prefix="aros-checks-")

    def hs071(self) -> CompiledNLP:
        """Hock–Schittkowski problem 71 (f* = 17.0140173), compiled afresh."""
        import pyomo.environ as pyo

        from ..nlp.compiled import compile_model

        m = pyo.ConcreteModel(name="hs071")
        start = {1: 1.0, 2: 5.0, 3: 5.0, 4: 1.0}
        m.x = pyo.Var([1, 2, 3, 4], bounds=(1.0, 5.0), initialize=start)
        m.product = pyo.Constraint(expr=m.x[1] * m.x[2] * m.x[3] * m.x[4] >= 25.0)
        m.sphere = pyo.Constraint(expr=sum(m.x[i] ** 2 for i in m.x) == 40.0)
        m.objective = pyo.Objective(expr=m.x[1] * m.x[4] * (m.x[1] + m.x[2] + m.x[3]) + m.x[3])
        return compile_model(m)

    def warm(self) -> None:
        """Build whatever `solve` needs, so that building it is not taken for the solver's output."""

    def large(self, form: str = "trig") -> CompiledNLP:
        """A problem too large for a tight limit, in the algebraic form a plugin is handed (Solver.form)."""
        raise unittest.SkipTest("this bench has no large problem (judge/plugin_bench.HarnessBench has)")

    def solve(self, name: str, options: dict[str, Any], time_limit_s: float, log_dir: Path | None) -> Ran:
        raise unittest.SkipTest("this bench has no harness to solve with (HarnessBench has)")

    def judge(self, claim: Claim, feasible: bool) -> str:
        raise unittest.SkipTest("this bench has no harness to judge with (HarnessBench has)")


@contextlib.contextmanager
def terminal_output() -> Iterator[list[str]]:
    """What Python and C write to file descriptors 1 and 2 inside the block: [out, err] after it."""
    found: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        saved = os.dup(1), os.dup(2)
        os.dup2(out.fileno(), 1)
        os.dup2(err.fileno(), 2)
        try:
            with (
                open(1, "w", closefd=False) as text_out,
                open(2, "w", closefd=False) as text_err,
                contextlib.redirect_stdout(text_out),
                contextlib.redirect_stderr(text_err),
            ):
                yield found
        finally:
            with contextlib.suppress(Exception):
                ctypes.CDLL(None).fflush(None)
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for descriptor in saved:
                os.close(descriptor)
            for file in (out, err):
                file.seek(0)
                found.append(file.read().decode(errors="replace"))
