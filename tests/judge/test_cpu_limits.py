"""Solve limits are CPU seconds, whatever the load (issue 21, item 6): every test here would fail
if a limit were wall time. A solve that sleeps past its limit is not a time_limit (a wall-clock
kill comes only at the backstop, a multiple of the limit); one that burns CPU past it is, through
its solver's own CPU clock, the plugin's CPU check, or the worker's RLIMIT_CPU; and the plugins
hand their solvers the CPU option, not the wall one.

Nothing here asserts how fast anything runs: sleeps are wall time that costs no CPU, and the
bounds asserted follow from the limits (a kill cannot come before its deadline)."""

from __future__ import annotations

import json
import math
import os
import re
import resource
import signal
import time
from pathlib import Path

import pytest
from support.fake_solvers import FakeSolver
from support.hs071 import hs071

from aros_bench.errors import UserError
from aros_bench.judge.cpu_limit import cpu_limited, soft_limit_s, used_cpu_s
from aros_bench.judge.solve import solve_one
from aros_bench.nlp.compiled import CompiledNLP
from aros_bench.solvers import base, registry
from aros_bench.solvers.ampl import AmplSolver
from aros_bench.solvers.base import WORKER_ENV, Claim, Limits, SolveResult, cpu_kill_s, wall_backstop_s
from aros_bench.store.reading import read_records
from aros_bench.sweep import worker
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep

SLEEP_S = 7.0  # longer than the old wall-clock kill of a 1 s limit (1 s + 5 s grace)


def burn(seconds: float) -> None:
    """Spend `seconds` of this process's CPU, nearly all of it user time (IPOPT's and SCIP's
    clocks count user time only; each look at the clock is a system call)."""
    began = used_cpu_s()
    while used_cpu_s() - began < seconds:
        for _ in range(20000):
            pass


def _delegate(nlp, limits):
    """Solve with ipopt at its defaults, under the same limits."""
    ipopt = registry.get("ipopt")
    return ipopt.solve(nlp, ipopt.options.merge("ipopt", {}), limits)


class Sleeps(FakeSolver):
    """Waits SLEEP_S of wall time (no CPU), then solves."""

    name = "test-cpu-sleeps"

    def solve(self, nlp, options, limits):
        time.sleep(SLEEP_S)
        return _delegate(nlp, limits)


class Waits(FakeSolver):
    """Never returns and spends no CPU: only the wall-clock backstop can end it."""

    name = "test-cpu-waits"

    def solve(self, nlp, options, limits):
        while True:
            time.sleep(0.05)


class Burns(FakeSolver):
    """Never returns and ignores its limit, burning CPU: only RLIMIT_CPU can end it."""

    name = "test-cpu-burns"

    def solve(self, nlp, options, limits):
        while True:
            pass


class SlowSetup(FakeSolver):
    """Spends SETUP_CPU_S of CPU in setup (booked in build_s, not the solve's), then solves."""

    name = "test-cpu-slow-setup"
    SETUP_CPU_S = 3.0

    def setup(self, nlp, options, limits):
        burn(self.SETUP_CPU_S)

    def solve(self, nlp, options, limits):
        return _delegate(nlp, limits)


FAKES = (Sleeps, Waits, Burns, SlowSetup)


@pytest.fixture
def fakes():
    for fake in FAKES:
        registry.register(fake.name, fake)
    yield
    for fake in FAKES:
        registry.unregister(fake.name)


def solve_in_worker(tmp_path: Path, solver: str, limit_s: float = 1.0) -> dict:
    """One P1a solve of `solver` as a sweep runs it (a forked worker), its record."""
    config = tmp_path / "sweep.toml"
    config.write_text(f'problems = ["P1a"]\nsolvers = ["{solver}"]\ntime_limit_s = {limit_s}\n')
    out = tmp_path / "run"
    Sweep(load_config(config), out, jobs=1, repeats=None, resume=False).execute()
    (record,) = read_records(out)
    return record


# --- the numbers ----------------------------------------------------------------------------------
def test_the_limits_and_the_backstop():
    assert cpu_kill_s(60.0) == pytest.approx(66.0)  # limit + max(5 s, 10 %)
    assert cpu_kill_s(1.0) == pytest.approx(6.0)
    for limit in (0.5, 1.0, 60.0, 600.0):
        assert wall_backstop_s(limit) == pytest.approx(base.WALL_MULTIPLE * limit)
        assert worker.kill_deadline_s(limit) == pytest.approx(wall_backstop_s(limit) + worker.KILL_GRACE_S)
        if limit >= 10:  # a solve given a third of a core still reaches its CPU kill first
            assert 3 * cpu_kill_s(limit) < worker.kill_deadline_s(limit)
    assert base.WALL_MULTIPLE >= 4
    assert soft_limit_s(60.0, 2.3) == math.ceil(2.3 + 66.0)


def test_rlimit_is_set_for_the_solve_alone_and_only_in_a_worker(monkeypatch):
    monkeypatch.delenv(WORKER_ENV, raising=False)
    before = resource.getrlimit(resource.RLIMIT_CPU)
    with cpu_limited(2.0):
        assert resource.getrlimit(resource.RLIMIT_CPU) == before  # it would end this very process

    def in_a_worker() -> str:  # a forked child, as a solve runs (an armed CPU timer stays with it)
        before = resource.getrlimit(resource.RLIMIT_CPU)
        low = soft_limit_s(2.0, used_cpu_s())
        with cpu_limited(2.0):
            inside = resource.getrlimit(resource.RLIMIT_CPU)
            high = soft_limit_s(2.0, used_cpu_s())
        return json.dumps([before, low, inside, high, resource.getrlimit(resource.RLIMIT_CPU)])

    outcome = worker.in_child(in_a_worker, limit_s=10.0, memory_cap=4 << 30)
    before, low, (soft, hard), high, after = json.loads(outcome.payload)
    assert low <= soft <= high and hard == before[1]  # relative to the CPU used when the solve starts
    assert after == before  # our checks after it are not charged


# --- in a worker, as a sweep runs a solve -----------------------------------------------------------
def test_sleeping_past_the_limit_is_not_a_time_limit(fakes, tmp_path):
    record = solve_in_worker(tmp_path, Sleeps.name, limit_s=1.0)
    assert record["status"] == "optimal", (record["status"], record["message"])
    assert record["wall_s"] >= SLEEP_S and record["cpu_s"] < 1.0


def test_a_solve_that_neither_ends_nor_spends_cpu_is_killed_at_the_backstop(fakes, tmp_path, monkeypatch):
    monkeypatch.setattr(worker, "KILL_GRACE_S", 1.0)  # the test waits 4 s + 1 s, not 4 s + 10 s
    record = solve_in_worker(tmp_path, Waits.name, limit_s=1.0)
    assert record["status"] == "time_limit"
    assert "wall-clock backstop" in record["message"], record["message"]
    assert record["wall_s"] >= base.WALL_MULTIPLE * 1.0  # not before the multiple
    assert record["cpu_s"] is not None and record["cpu_s"] < 1.0


@pytest.mark.serial  # RLIMIT_CPU against rusage: no other test beside it (support/serial.py)
def test_burning_cpu_past_the_limit_is_a_time_limit_by_rlimit_cpu(fakes, tmp_path, monkeypatch):
    monkeypatch.setattr(base, "CPU_ALLOWANCE_S", 0.5)  # killed at 1.5 s of CPU rather than 6 s
    monkeypatch.setattr(worker, "KILL_GRACE_S", 600.0)  # whatever the load, the backstop stays out of it
    record = solve_in_worker(tmp_path, Burns.name, limit_s=1.0)
    assert record["status"] == "time_limit", (record["status"], record["message"])
    assert "RLIMIT_CPU" in record["message"], record["message"]
    assert record["cpu_s"] >= cpu_kill_s(1.0) - 0.05  # the whole worker's CPU: at least the kill's
    assert record["wall_s"] >= 0.9 * record["cpu_s"]  # one thread: wall time is no less than its CPU


@pytest.mark.serial  # RLIMIT_CPU against rusage: no other test beside it (support/serial.py)
def test_setup_is_not_charged_to_the_solve(fakes, tmp_path, monkeypatch):
    monkeypatch.setattr(base, "CPU_ALLOWANCE_S", 0.5)  # a limit counted from the fork: 1.5 s < setup
    monkeypatch.setattr(worker, "KILL_GRACE_S", 600.0)
    record = solve_in_worker(tmp_path, SlowSetup.name, limit_s=1.0)
    assert record["status"] == "optimal", (record["status"], record["message"])
    assert record["build_s"] >= SlowSetup.SETUP_CPU_S


# --- each plugin's own clock ------------------------------------------------------------------------
@pytest.fixture
def hs071_nlp() -> CompiledNLP:
    return hs071()


def slowed(nlp: CompiledNLP, pause) -> CompiledNLP:
    """The nlp with `pause()` before every objective value (for the plugins fed our callbacks)."""
    f = nlp.f

    def paused(x):
        pause()
        return f(x)

    nlp.f = paused  # type: ignore[method-assign]
    return nlp


CALLBACK_PLUGINS = ["scipy-slsqp", "scipy-trust-constr", "nlopt-slsqp", "nlopt-auglag", "uno-filtersqp"]
PAUSE_S = 0.25
LIMIT_S = 1.0


def usable(name: str):
    solver = registry.get(name)
    ok, why = solver.available()
    if not ok:
        pytest.skip(f"{name}: {why}")
    return solver


# nlopt-auglag is left out here: its 196 evaluations would wait 49 s (its CPU check is nlopt-slsqp's)
@pytest.mark.parametrize("name", [n for n in CALLBACK_PLUGINS if n != "nlopt-auglag"] + ["cyipopt"])
def test_waiting_in_the_callbacks_does_not_spend_the_limit(name, hs071_nlp):
    solver = usable(name)
    nlp = slowed(hs071_nlp, lambda: time.sleep(PAUSE_S))
    result = solver.solve(nlp, solver.options.merge(name, {}), Limits(time_s=LIMIT_S))
    assert result.claim == Claim.CONVERGED, result.solver_status
    assert result.evaluations["f"] * PAUSE_S > LIMIT_S  # a wall-clock limit would have stopped it


@pytest.mark.parametrize("name", [*CALLBACK_PLUGINS, "cyipopt"])
def test_spending_cpu_in_the_callbacks_ends_on_the_limit(name, hs071_nlp):
    solver = usable(name)
    nlp = slowed(hs071_nlp, lambda: burn(0.1))
    result = solver.solve(nlp, solver.options.merge(name, {}), Limits(time_s=0.2))
    assert result.claim == Claim.TIME_LIMIT, result.solver_status


def test_ipopt_is_given_max_cpu_time(hs071_nlp, tmp_path):
    for name in ("ipopt", "ipopt-lbfgs"):
        solver = registry.get(name)
        log = tmp_path / f"{name}.log"
        options = solver.options.merge(name, {"print_user_options": "yes"})
        solver.solve(hs071_nlp, options, Limits(time_s=7.25, log_path=log))
        listed = log.read_text()  # IPOPT's own list of the options it was set
        assert re.search(r"max_cpu_time = 7\.25\s", listed), listed[:2000]
        assert "max_wall_time" not in listed


def test_cyipopt_is_given_max_cpu_time(hs071_nlp, tmp_path):
    solver = usable("cyipopt")
    log = tmp_path / "cyipopt.log"
    options = solver.options.merge("cyipopt", {"print_user_options": "yes"})
    solver.solve(hs071_nlp, options, Limits(time_s=7.25, log_path=log))
    listed = log.read_text()
    assert re.search(r"max_cpu_time = 7\.25\s", listed), listed[:2000]
    assert "max_wall_time" not in listed


@pytest.mark.parametrize("name", ["ipopt", "cyipopt", "scip"])
def test_a_wall_clock_option_is_refused(name):
    solver = usable(name)
    key = {"scip": "timing/clocktype"}.get(name, "max_wall_time")
    with pytest.raises(UserError, match="time limit"):
        solver.options.merge(name, {key: 2 if name == "scip" else 5.0})


def test_scip_runs_on_its_cpu_clock(hs071_nlp, monkeypatch):
    solver = usable("scip")
    import pyscipopt

    made = []

    class Recorded(pyscipopt.Model):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            made.append(self)

    monkeypatch.setattr(pyscipopt, "Model", Recorded)
    solver.solve(hs071_nlp, solver.options.merge("scip", {}), Limits(time_s=7.25))
    (model,) = made
    assert model.getParam("timing/clocktype") == 1  # CPU user seconds (2, SCIP's default, is wall)
    assert model.getParam("limits/time") == pytest.approx(7.25)


def test_bonmin_limits_are_cpu_ones(hs071_nlp, monkeypatch):
    solver = usable("bonmin")
    import casadi  # the plugin loads it when it builds a solver, and builds with casadi.nlpsol

    seen = []
    real = casadi.nlpsol

    def recording(name, plugin, problem, settings):
        seen.append(settings)
        return real(name, plugin, problem, settings)

    monkeypatch.setattr(casadi, "nlpsol", recording)
    solver.setup(hs071_nlp, solver.options.merge("bonmin", {}), Limits(time_s=7.25))
    (settings,) = seen
    assert settings["bonmin.time_limit"] == settings["bonmin.max_cpu_time"] == pytest.approx(7.25)


# --- a subprocess solver (ampl:<exe>) ------------------------------------------------------------
def fake_executable(folder: Path, name: str, body: str) -> str:
    path = folder / name
    path.write_text("#!/bin/sh\n" + body)
    path.chmod(0o755)
    return name


@pytest.mark.serial  # RLIMIT_CPU against rusage: no other test beside it (support/serial.py)
def test_an_executable_burning_cpu_is_ended_by_its_rlimit(hs071_nlp, tmp_path, monkeypatch):
    name = fake_executable(tmp_path, "aros-fake-burner", "while :; do :; done\n")
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ.get('PATH', '')}")
    monkeypatch.setattr(base, "CPU_ALLOWANCE_S", 0.5)  # its RLIMIT_CPU: 1 s
    monkeypatch.setattr(base, "WALL_MULTIPLE", 100.0)  # the backstop (50 s) stays out of it
    result = AmplSolver(name).solve(hs071_nlp, {}, Limits(time_s=0.5))
    assert result.claim == Claim.TIME_LIMIT and result.x is None
    assert "RLIMIT_CPU" in result.message, result.message


def test_an_executable_that_only_waits_is_killed_at_the_backstop(hs071_nlp, tmp_path, monkeypatch):
    name = fake_executable(tmp_path, "aros-fake-waiter", "exec sleep 30\n")
    monkeypatch.setenv("PATH", f"{tmp_path}{os.pathsep}{os.environ.get('PATH', '')}")
    began = time.monotonic()
    result = AmplSolver(name).solve(hs071_nlp, {}, Limits(time_s=0.5))
    assert time.monotonic() - began >= wall_backstop_s(0.5)  # not at the 0.5 s limit
    assert result.claim == Claim.TIME_LIMIT and "wall-clock backstop" in result.message


def test_sigxcpu_is_a_time_limit_outcome():
    outcome = worker.ChildExit("", None, False, signal.SIGXCPU.name, None, 6.0, 7.0)
    assert outcome.over_cpu
    assert not worker.ChildExit("", None, True, "SIGKILL", None, 1.0, 14.0).over_cpu


class SetupThenAtOnce(FakeSolver):
    """Test plugin: 0.3 s of CPU in setup (as casadi generating derivative code), a quick solve."""

    name = "test-slow-setup"

    def setup(self, nlp, options, limits):
        began = time.process_time()
        while time.process_time() - began < 0.3:
            pass

    def solve(self, nlp, options, limits):
        return SolveResult(x=nlp.x0.copy(), claim=Claim.CONVERGED, solver_status="done")


@pytest.fixture
def slow_setup():
    registry.register("test-slow-setup", SetupThenAtOnce)
    yield "test-slow-setup"
    registry.unregister("test-slow-setup")


def test_setup_is_booked_under_build_s_not_cpu_s(p1a_prepared, slow_setup):
    record = solve_one(p1a_prepared, slow_setup, None, 10.0, "t")
    assert record.cpu_s < 0.1
    assert record.build_s >= p1a_prepared.build_s + 0.29
