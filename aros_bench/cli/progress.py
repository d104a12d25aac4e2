"""Progress of a sweep on stderr, as a callback update(done, total, label): a rich bar with ETA on a
terminal, plain lines (done/total, elapsed, the last solve) anywhere else — CI, `2>log`, `tee`."""

from __future__ import annotations

import contextlib
import sys
import time
from collections.abc import Callable, Iterator

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn


@contextlib.contextmanager
def progress_bar() -> Iterator[Callable[[int, int, str], None]]:
    if not sys.stderr.isatty():
        yield plain_lines()
        return
    console = Console(stderr=True)
    columns = (
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeRemainingColumn(),
        TextColumn("{task.fields[last]}"),
    )
    with Progress(*columns, console=console, transient=False) as progress:
        task = progress.add_task("sweep", total=None, last="")

        def update(done: int, total: int, label: str) -> None:
            progress.update(task, completed=done, total=total, last=label)

        yield update


def plain_lines() -> Callable[[int, int, str], None]:
    """One line per finished solve: `[  3/12] 0:00:05 P1a ipopt s0 r0: optimal`."""
    began = time.monotonic()

    def update(done: int, total: int, label: str) -> None:
        if not label:  # the start: say how much there is
            click.echo(f"sweep: {total} solves to run", err=True)
            return
        elapsed = int(time.monotonic() - began)
        width = len(str(total))
        stamp = f"{elapsed // 3600}:{elapsed // 60 % 60:02d}:{elapsed % 60:02d}"
        click.echo(f"[{done:>{width}}/{total}] {stamp} {label}", err=True)

    return update
