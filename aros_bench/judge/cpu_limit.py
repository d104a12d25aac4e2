"""The CPU limit of a solve in a worker process: RLIMIT_CPU, for every solver alike.

A solve's limit is CPU seconds (solvers/base.py). Plugins hand it to their solver's own CPU clock
where there is one; this is the limit that holds whatever a solver does with it (SNOPT 7.4 ignores
its own, a solver may spend long in one iteration). The soft RLIMIT_CPU is set, just before the
solve, to the CPU the worker has used so far plus base.cpu_kill_s(limit) — so the worker's setup
before it (build_s) is not charged to the solver — and put back when the solve returns, so our
verification after it (check_s) is not either. A solve that passes it is ended by SIGXCPU (the
worker, sweep/worker.py, keeps its default action) and recorded as `time_limit`.

Only in a worker (base.in_worker): anywhere else the signal would end the command itself, so there
a solver's own limit is all there is.
"""

from __future__ import annotations

import contextlib
import math
import resource
from collections.abc import Iterator

from ..solvers.base import cpu_kill_s, in_worker


def used_cpu_s() -> float:
    """CPU seconds this process has used (user + system), as RLIMIT_CPU counts them."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def soft_limit_s(limit_s: float, used_s: float) -> int:
    """The soft RLIMIT_CPU (whole seconds, rounded up) for a solve of `limit_s` CPU seconds that
    starts when the process has used `used_s`."""
    return math.ceil(used_s + cpu_kill_s(limit_s))


@contextlib.contextmanager
def cpu_limited(limit_s: float) -> Iterator[None]:
    """The solve inside runs under RLIMIT_CPU at its limit (plus the allowance), in a worker."""
    if not in_worker():
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_CPU)
    target = soft_limit_s(limit_s, used_cpu_s())
    if hard != resource.RLIM_INFINITY:
        target = min(target, hard)
    resource.setrlimit(resource.RLIMIT_CPU, (target, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))
