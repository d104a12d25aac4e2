"""Preparing an instance (nlp/prepared.py) under a CPU bound, in a way Ctrl-C and SIGTERM stop
within a second (issue 22 item 26).

casadi builds and differentiates a large instance in C++ calls that each run for minutes without
returning to Python, and a signal handler waits for the thread it is to run in (a SIGTERM took
95 s). Those calls release the GIL, so the preparation runs in a thread of its own and the main
thread only waits, in turns of TURN_S: a signal acts at once, and each turn compares the CPU the
preparation has used (its thread's clock, plus its C compiler's) with its bound. A thread cannot be
killed: one given up on (interrupted, or past its bound) is left to the exit of the process, which
`run` and `bench` reach at once; nothing it built is kept, and the compile it started is killed
with its whole session and its build folder removed (nlp/cache.stop_compiles).
"""

from __future__ import annotations

import os
import resource
import threading
import time
from pathlib import Path

from ..errors import UserError
from ..judge.record_view import instance_label
from ..nlp import cache
from ..nlp.prepared import Prepared, known_prepared, prepare, remember_prepared
from ..problem.instance import Instance
from .worker import kill_deadline_s

TURN_S = 0.2
abandoned = False  # a preparation was given up on: its thread still runs (cli/app.py exits at once)


class PreparationStopped(UserError):
    """A preparation passed its bound and was given up on."""


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _session_cpu_s(sessions: set[int]) -> float:
    """CPU seconds of the live processes of these sessions (a compile: cc and its passes), from
    /proc (Linux; 0 where it cannot be read)."""
    total = 0
    for entry in Path("/proc").iterdir() if sessions else ():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if int(fields[3]) in sessions:  # session id; utime, stime are fields 14, 15 of stat
            total += int(fields[11]) + int(fields[12])
    return total / os.sysconf("SC_CLK_TCK")


def prepared_within(instance: Instance, limit_s: float, adaptive: bool = False, advice: str = "") -> Prepared:
    """prepare(instance) (and its assembly, for an adaptive grid), remembered for prepared_for;
    PreparationStopped once it has used more than `limit_s` CPU seconds, or is still at it at the
    wall-clock backstop a solve of that limit has (sweep/worker.kill_deadline_s). `advice` ends
    that message (what the user can do)."""
    held = known_prepared(instance)
    if held is not None and (not adaptive or held._assembly is not None):
        return held
    done = threading.Event()
    result: dict[str, object] = {}

    def work() -> None:
        try:
            prepared = held or prepare(instance)
            if adaptive:
                prepared.assembly  # noqa: B018
            result["prepared"] = prepared
        except BaseException as exc:  # handed to the waiting thread
            result["error"] = exc
        finally:
            done.set()

    children_before, began = _children_cpu_s(), time.monotonic()
    thread = threading.Thread(target=work, name=f"prepare {instance.name}", daemon=True)
    thread.start()
    clock = time.pthread_getcpuclockid(thread.ident or 0)
    try:
        while not done.wait(TURN_S):
            try:
                used = time.clock_gettime(clock)
            except OSError:  # the thread has just ended
                continue
            used += _children_cpu_s() - children_before + _session_cpu_s(set(cache.RUNNING))
            over = used > limit_s or time.monotonic() - began > kill_deadline_s(limit_s)
            if over and not done.is_set():
                raise PreparationStopped(
                    f"preparing {describe(instance)} was stopped after {used:.0f} s of CPU and "
                    f"{time.monotonic() - began:.0f} s: it passed its bound of {limit_s:g} s CPU"
                    f"{'; ' + advice if advice else ''}"
                )
    except BaseException:  # Ctrl-C, SIGTERM, the bound: the compiler's session would outlive us
        global abandoned
        abandoned = True
        cache.stop_compiles()
        raise
    if "error" in result:
        raise result["error"]  # type: ignore[misc]
    prepared = result["prepared"]
    assert isinstance(prepared, Prepared)
    remember_prepared(prepared)
    return prepared


def describe(instance: Instance) -> str:
    """`P4b Δ=0.1 (N_T = 10, 3 objects)`: what a preparation is of."""
    grid = instance.grid
    objects = len(instance.scene.obstacles) + 1
    label = instance_label((instance.name, None if grid is None else grid.dt, "fixed"))
    steps = f"N_T = {grid.n_steps}, " if grid is not None else ""
    return f"{label} ({steps}{objects} object{'s' * (objects > 1)})"
