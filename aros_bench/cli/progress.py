"""Progress of a sweep on stderr, as a callback update(done, total, label, trouble): a rich bar with
ETA on a terminal, plain lines (done/total, elapsed, ETA, the solves killed at a limit or crashed
by status, the last solve) anywhere else —
CI, `2>log`, `tee`. Both name the backend (for Dask, its dashboard's address)."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

Update = Callable[[int, int, str, str], None]


@contextlib.contextmanager
def progress_bar(backend: str = "") -> Iterator[Update]:
    if not sys.stderr.isatty():
        yield plain_lines(backend)
        return
    console = Console(stderr=True)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[errors]}"),
        TextColumn("{task.fields[last]}"),
    )
    if backend:  # on its own line: a bar's width would cut a dashboard's address short
        console.print(f"sweep on {backend}", soft_wrap=True, highlight=False)
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task("sweep", total=None, last="", errors="")

        def update(done: int, total: int, label: str, trouble: str) -> None:
            progress.update(task, completed=done, total=total, last=label, errors=trouble)

        yield update


def _clock(seconds: float) -> str:
    whole = int(seconds)
    return f"{whole // 3600}:{whole // 60 % 60:02d}:{whole % 60:02d}"


def plain_lines(backend: str = "") -> Update:
    """One line per finished solve: `[  3/12] 0:00:05 eta 0:00:15 P1a ipopt s0 r0: optimal`, with
    `1 time_limit, 2 error` (killed at a limit; crashed or lost) once there are any."""
    began = time.monotonic()

    def update(done: int, total: int, label: str, trouble: str) -> None:
        if not label:  # the start: say how much there is, and where it runs
            where = f" ({backend})" if backend else ""
            click.echo(f"sweep: {total} solves to run{where}", err=True)
            return
        elapsed = time.monotonic() - began
        eta = f" eta {_clock(elapsed / done * (total - done))}" if done else ""
        width = len(str(total))
        shown = f" {trouble}" if trouble else ""
        click.echo(f"[{done:>{width}}/{total}] {_clock(elapsed)}{eta}{shown} {label}", err=True)

    return update
