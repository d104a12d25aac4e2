"""Loaded by the test Dask workers (`dask worker --preload support.dask_preload`, tests/ on PYTHONPATH):
its dask_setup registers the test-only solver that kills the Dask worker running it."""

import os
import signal

from aros_bench.solvers import registry
from support.fake_solvers import FakeSolver

KILLER = "kills-its-dask-worker"


class KillsItsDaskWorker(FakeSolver):
    """Its solve (in the isolated child) kills the child's parent: the Dask worker process."""

    name = KILLER

    def solve(self, nlp, options, limits):
        os.kill(os.getppid(), signal.SIGKILL)
        signal.pause()


def register() -> None:
    registry.register(KILLER, KillsItsDaskWorker)


def dask_setup(worker) -> None:
    """Dask calls it when the worker starts; importing this module registers nothing (the test
    process imports it too, and its registry must stay as the other tests expect)."""
    register()
