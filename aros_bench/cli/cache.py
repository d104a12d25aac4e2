"""`aros-bench cache info|clear|warm`: the compiled engine's disk cache (nlp/cache.py).

- `info`: the folder and its entries with their sizes.
- `clear`: removes every entry; the next Pb compiles again (about 10 s per object count).
- `warm`: compiles the engine for the packaged scenes now (`make setup` runs it), so the first
  solve does not pay for it; without a C compiler it loads what the cache holds, else says so and
  the flat SX path is used. A cache folder that is not the user's own is an error (exit 2).
"""

from __future__ import annotations

import time

import click

from ..errors import UserError
from ..models.catalog import PAPER_SCENES, resolve_scene
from ..nlp import cache
from ..nlp.engine import compiled_point
from ..robot.data import Robot


@click.group("cache")
def cache_command() -> None:
    """The compiled engine's cache (~/.cache/aros-bench or $AROS_BENCH_CACHE)."""


@cache_command.command("info")
def info_command() -> None:
    """Where the cache is and what it holds."""
    found = cache.info()
    click.echo(f"cache folder: {found.folder}")
    if found.unsafe:
        click.echo(f"aros-bench: warning: {found.unsafe}", err=True)
    for name, size in found.entries:
        click.echo(f"  {name}  {size / 1e6:.1f} MB")
    count = len(found.entries)
    click.echo(f"{count} {'entry' if count == 1 else 'entries'}, {found.total_bytes / 1e6:.1f} MB")


@cache_command.command("clear")
def clear_command() -> None:
    """Remove every entry."""
    removed = cache.clear()
    click.echo(f"removed {removed} {'entry' if removed == 1 else 'entries'} from {cache.cache_dir()}")


@cache_command.command("warm")
def warm_command() -> None:
    """Compile the engine for the packaged scenes' robot and object counts."""
    wanted: dict[int, Robot] = {}
    for name in PAPER_SCENES:
        scene, _ = resolve_scene(f"{name}b", None, None)
        wanted.setdefault(len(scene.obstacles) + 1, scene.robot)
    began = time.perf_counter()
    try:
        for count, robot in sorted(wanted.items()):
            compiled_point(robot, count)
    except cache.UnsafeCache as exc:  # asked for explicitly: an error, not a fallback
        raise UserError(str(exc)) from None
    except cache.EngineUnavailable as exc:
        click.echo(
            f"aros-bench: warning: {exc}; Pb will be evaluated with casadi's SX virtual machine", err=True
        )
        return
    counts = " and ".join(str(c) for c in sorted(wanted))
    spent = time.perf_counter() - began
    click.echo(f"compiled engine ready for {counts} objects in {spent:.1f} s ({cache.cache_dir()})")
