"""What a command says while it runs (cli/progress.py): plain lines when stderr is not a terminal, and
troubled solves counted by status as the summary counts them."""

from __future__ import annotations

import os
import signal

import pytest
from support.cli import aros
from support.fake_solvers import FakeSolver

from aros_bench.cli.progress import plain_lines
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, SolveResult
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep


def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a", "P2a"]\nsolvers = ["ipopt"]\n')
    ran = aros("bench", "--config", config, "--out", tmp_path / "out")
    assert ran.code == 0
    err = ran.err
    assert "sweep: 2 solves to run" in err
    assert "[1/2] " in err and "[2/2] " in err and "P2a ipopt s0 r0: " in err
    assert "\x1b[" not in err  # no terminal control codes


class OutOfTime(FakeSolver):
    name = "test-out-of-time"

    def solve(self, nlp, options, limits):
        return SolveResult(x=None, claim=Claim.TIME_LIMIT, solver_status="stopped at its limit")


class Crashes(FakeSolver):
    name = "test-crashes"

    def solve(self, nlp, options, limits):
        os.kill(os.getpid(), signal.SIGABRT)
        return SolveResult(x=None, claim=Claim.CONVERGED, solver_status="unreachable")


@pytest.fixture
def troubled():
    for plugin in (OutOfTime, Crashes):
        registry.register(plugin.name, plugin)
    yield
    for plugin in (OutOfTime, Crashes):
        registry.unregister(plugin.name)


def test_progress_names_time_limits_and_errors_apart(tmp_path, troubled, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["test-out-of-time", "test-crashes", "ipopt"]\n')
    sweep = Sweep(
        load_config(config), tmp_path / "run", jobs=1, repeats=None, resume=False, progress=plain_lines()
    )
    counts = sweep.execute()
    assert counts["time_limit"] == 1 and counts["error"] == 1 and counts["optimal"] == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "1 time_limit, 1 error" in last
    assert "errors" not in last
