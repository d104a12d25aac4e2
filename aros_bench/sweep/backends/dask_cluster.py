"""Connecting a sweep to Dask distributed: `--scheduler ADDRESS` (a running `dask scheduler`) or
`--scheduler local:N` (a LocalCluster of N single-threaded worker processes on 127.0.0.1, started
and closed here). Bad input — an address nobody answers at within 5 s, `local:0`, workers that run
another aros-bench — is one line (UserError), never a hang.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import socket
from collections.abc import Iterator
from typing import Any

from ...errors import UserError
from .dask_sweep import WORKERS_TIMEOUT_S, DaskBackend
from .dask_task import worker_identity

LOCAL_PREFIX = "local:"
LOCAL_PER_CORE = 4  # local:N beyond this many workers per core only thrashes the machine
CONNECT_TIMEOUT_S = 5.0  # an unreachable scheduler is one line after this, never a hang
# The client resubmits (allowed-failures 0); forked workers start with this package imported
# (spawned ones would spend seconds importing it again); the preload leaves Ctrl-C to the client.
LOCAL_CLUSTER = {
    "distributed.scheduler.allowed-failures": 0,
    "distributed.worker.multiprocessing-method": "fork",
    "distributed.worker.preload": ["aros_bench.sweep.backends.dask_task"],
}


def parse_scheduler(scheduler: str) -> tuple[str, int | str]:
    """('local', N) for local:N, ('address', ADDRESS) otherwise; bad input is a UserError."""
    scheduler = scheduler.strip()  # "local:2 " from a shell variable is local:2
    if scheduler.startswith(LOCAL_PREFIX):
        count = scheduler.removeprefix(LOCAL_PREFIX).strip()
        if not count.isdigit() or int(count) < 1:
            raise UserError(f"--scheduler {scheduler}: local:N needs N ≥ 1 worker processes")
        cores = os.cpu_count() or 1
        if int(count) > LOCAL_PER_CORE * cores:
            raise UserError(
                f"--scheduler {scheduler}: at most {LOCAL_PER_CORE} worker processes per core here "
                f"({LOCAL_PER_CORE * cores} on {cores} cores)"
            )
        return "local", int(count)
    if not scheduler.strip():
        raise UserError("--scheduler: expected ADDRESS (tcp://HOST:PORT) or local:N")
    return "address", scheduler


def _import_distributed() -> Any:
    os.environ.setdefault("DASK_LOGGING__DISTRIBUTED", "critical")  # workers inherit it
    try:
        import distributed
    except ImportError as exc:
        raise UserError(
            f"--backend dask needs dask and distributed ({exc}); install them with "
            "pip install 'aros-bench[dask]' (make setup does)"
        ) from None
    for name in ["distributed", *logging.root.manager.loggerDict]:  # its config sets some by name
        if name.split(".")[0] in ("distributed", "tornado", "bokeh"):
            logging.getLogger(name).setLevel(logging.CRITICAL)  # our own lines say what went wrong
    return distributed


@contextlib.contextmanager
def dask_backend(scheduler: str) -> Iterator[DaskBackend]:
    """Connect (or start a LocalCluster), check the workers, and close what was opened."""
    kind, value = parse_scheduler(scheduler)
    distributed = _import_distributed()
    import dask

    with contextlib.ExitStack() as stack:
        if kind == "local":
            stack.enter_context(dask.config.set(LOCAL_CLUSTER))  # a nanny reads it again at a restart
            with _interrupts_held() as held:
                cluster = _local_cluster(distributed, int(value), held)
            stack.callback(cluster.close)
            if held:
                raise KeyboardInterrupt
            client = stack.enter_context(distributed.Client(cluster))
        else:
            client = _connect(distributed, str(value))
            stack.callback(client.close)
        _check_workers(client, scheduler)
        yield DaskBackend(client, client.dashboard_link if _has_dashboard(client) else None)


def _local_cluster(distributed: Any, workers: int, held: list[int]) -> Any:
    try:
        return distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            memory_limit=0,  # every solve has its own cap (sweep/worker.py)
        )
    except (OSError, RuntimeError, TimeoutError, ValueError) as exc:
        if held:  # a Ctrl-C came first
            raise KeyboardInterrupt from None
        raise UserError(f"--scheduler local:{workers}: the LocalCluster did not start ({exc})") from None


def _reachable(address: str) -> None:
    """A TCP scheduler that refuses the connection is said at once, one that does not answer
    after CONNECT_TIMEOUT_S (distributed.Client alone would retry until its timeout)."""
    scheme, _, rest = address.rpartition("://")
    if scheme not in ("", "tcp"):
        return  # tls://, ucx://, …: distributed.Client's own timeout applies
    host, _, port = rest.rpartition(":")
    if not port.isdigit():
        raise UserError(f"--scheduler {address}: expected tcp://HOST:PORT (or local:N)")
    try:
        socket.create_connection(
            (host.strip("[]") or "127.0.0.1", int(port)), timeout=CONNECT_TIMEOUT_S
        ).close()
    except OSError as exc:
        raise UserError(
            f"--scheduler {address}: no Dask scheduler answered ({exc.strerror or exc})"
        ) from None


@contextlib.contextmanager
def _interrupts_held() -> Iterator[list[int]]:
    """Ctrl-C while the LocalCluster starts is held (the caller raises it once the cluster can be
    closed): the workers forked meanwhile inherit this quiet handler, then their preload ignores
    SIGINT, instead of the traceback that Python's own handler would print in them."""
    held: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: held.append(signum))
    try:
        yield held
    finally:
        signal.signal(signal.SIGINT, previous)


TLS_KEYS = ("ca-file", "client.cert", "client.key")  # distributed.comm.tls.*: what a tls:// client needs


def _connect(distributed: Any, address: str) -> Any:
    _reachable(address)
    _tls_configured(address)
    try:
        return distributed.Client(address, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise UserError(
            f"--scheduler {address}: no Dask scheduler answered within {CONNECT_TIMEOUT_S:g} s ({exc})"
        ) from None
    except (TypeError, NotImplementedError, ImportError) as exc:  # ucx:// without its package, …
        scheme = address.partition("://")[0]
        raise UserError(
            f"--scheduler {address}: distributed cannot connect over {scheme}:// here "
            f"({type(exc).__name__}: {exc}); use tcp:// or tls:// (docs/distributed.md)"
        ) from None


def _tls_configured(address: str) -> None:
    """A tls:// scheduler needs the client's certificates in Dask's configuration; without them
    distributed fails with a TypeError about an ssl_context, so say what to set instead."""
    if not address.startswith("tls://"):
        return
    import dask

    missing = [k for k in TLS_KEYS if not dask.config.get(f"distributed.comm.tls.{k}", default=None)]
    if missing:
        variables = ", ".join(
            "DASK_DISTRIBUTED__COMM__TLS__" + k.upper().replace(".", "__").replace("-", "_") for k in missing
        )
        raise UserError(
            f"--scheduler {address}: TLS needs the client's certificates in Dask's config "
            f"(distributed.comm.tls.{', .'.join(missing)}; e.g. the variables {variables})"
        )


def _check_workers(client: Any, scheduler: str) -> None:
    """At least one worker, and every worker runs the same aros-bench as this client (one that
    joins later is checked by its first task, sweep/backends/dask_task.solve_task)."""
    try:
        client.wait_for_workers(1, timeout=WORKERS_TIMEOUT_S)
    except TimeoutError:
        raise UserError(
            f"--scheduler {scheduler}: no Dask worker joined within {WORKERS_TIMEOUT_S:g} s"
        ) from None
    try:
        found = client.run(worker_identity)
    except Exception as exc:  # a worker that cannot import aros_bench fails to unpickle the check
        raise UserError(
            f"--scheduler {scheduler}: a Dask worker cannot run aros-bench ({type(exc).__name__}: {exc}); "
            "install it on every worker with the same make setup (docs/distributed.md)"
        ) from None
    ours = worker_identity()
    for address, theirs in found.items():
        if theirs != ours:
            raise UserError(
                f"--scheduler {scheduler}: Dask worker {address} runs {theirs}, this client {ours}; "
                "install the same commit everywhere (docs/distributed.md)"
            )


def _has_dashboard(client: Any) -> bool:
    with contextlib.suppress(Exception):
        return "dashboard" in client.scheduler_info().get("services", {})
    return False
