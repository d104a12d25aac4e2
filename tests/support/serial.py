"""Tests marked `serial` run while no other test of the session runs, also under pytest-xdist
(`make test` runs the tests on three workers).

A test that compares the kernel's RLIMIT_CPU with the CPU a process reports (wait4's rusage) needs
the machine to itself: the kernel checks the limit against CPU sampled at each tick, rusage reports
the exact figure, and the two part when more processes want a core than there are cores (a worker
killed at 1.5 s by the limit reported 1.29 s while the other xdist worker ran a sweep beside it).

Without xdist every test runs alone anyway and nothing here takes a lock. Under xdist the workers
share two lock files in the session's temporary folder: `room`, which every test holds shared and a
serial test holds exclusively, and `gate`, which a serial test holds while it waits for the room, so
that the other worker's next test waits instead of keeping the room shared for ever. A worker holds
at most these two, always taken gate first: no two workers can wait on each other in a cycle.
"""

from __future__ import annotations

import contextlib
import fcntl
from collections.abc import Iterator
from pathlib import Path

MARK = "serial"


@contextlib.contextmanager
def _locked(path: Path, how: int) -> Iterator[None]:
    with path.open("a") as handle:
        fcntl.flock(handle, how)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


@contextlib.contextmanager
def turn(folder: Path, alone: bool) -> Iterator[None]:
    """A test's turn in `folder`'s room: alone in it, or beside other tests that are not alone."""
    gate, room = folder / "serial-gate.lock", folder / "serial-room.lock"
    if alone:
        with _locked(gate, fcntl.LOCK_EX), _locked(room, fcntl.LOCK_EX):
            yield
        return
    with contextlib.ExitStack() as held:
        with _locked(gate, fcntl.LOCK_EX):
            held.enter_context(_locked(room, fcntl.LOCK_SH))
        yield
