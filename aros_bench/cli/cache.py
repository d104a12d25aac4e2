"""`aros-bench cache info|clear|warm`: the compiled engine's disk cache (nlp/cache.py).

- `info`: the folder and its entries with their sizes.
- `clear`: removes every entry; the next Pb compiles again (about 10 s per object count).
- `warm [--objects 1-6]`: compiles the engine now for the given object counts, by default those
  the packaged scenes P1–P4 and the suite need (`make setup` runs it), so the first solve does not
  pay for it; without a C compiler it loads what the cache holds, else says so and
  the flat SX path is used. A cache folder that is not the user's own is an error (exit 2).
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import click

from ..errors import UserError
from ..nlp import cache

if TYPE_CHECKING:  # the engine and the scenes (casadi, numpy) load when `warm` runs, not for --help
    from ..robot.data import Robot

MAX_OBJECTS = 64  # more is a typo: each count is a compile of about 15 s more than the last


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


def object_counts(text: str) -> list[int]:
    """`1-6`, `2,4` or `1-3,6` → the object counts, sorted, each once."""
    counts: set[int] = set()
    for item in (part.strip() for part in text.split(",")):
        low, dash, high = item.partition("-")
        try:
            first, last = int(low), int(high if dash else low)
        except ValueError:
            raise UserError(f"--objects {text!r}: expected counts such as 1-6 or 2,4") from None
        if first < 1 or last < first or last > MAX_OBJECTS:
            raise UserError(f"--objects {text!r}: counts run from 1 to {MAX_OBJECTS}, low to high")
        counts.update(range(first, last + 1))
    return sorted(counts)


def packaged_needs() -> dict[tuple[str, int], Robot]:
    """(robot, object count) of every packaged scene: P1–P4 and the suite (problems/suite)."""
    from ..models.catalog import PAPER_SCENES
    from ..nlp.instant_rows import robot_key
    from ..problem.scene import load_scene, packaged_scene_file, problems_dir

    files = [packaged_scene_file(name) for name in PAPER_SCENES]
    files += sorted((problems_dir() / "suite").glob("s*.toml"))
    wanted: dict[tuple[str, int], Robot] = {}
    for path in files:
        scene = load_scene(path)
        wanted.setdefault((robot_key(scene.robot), len(scene.obstacles) + 1), scene.robot)
    return wanted


@cache_command.command("warm")
@click.option(
    "--objects",
    "objects",
    default=None,
    metavar="COUNTS",
    help="Object counts to compile for (obstacles + target), e.g. 1-6 or 2,4 "
    "[default: what the packaged scenes P1–P4 and the suite need].",
)
def warm_command(objects: str | None) -> None:
    """Compile the engine for the packaged scenes' robot and object counts."""
    from ..models.catalog import PAPER_SCENES
    from ..nlp.engine import compiled_point
    from ..nlp.instant_rows import robot_key
    from ..problem.scene import load_scene, packaged_scene_file

    if objects is None:
        wanted = packaged_needs()
    else:
        robot = load_scene(packaged_scene_file(PAPER_SCENES[0])).robot
        wanted = {(robot_key(robot), count): robot for count in object_counts(objects)}
    began = time.perf_counter()
    try:
        for (_, count), robot in sorted(wanted.items(), key=lambda item: item[0][1]):
            compiled_point(robot, count)
    except cache.UnsafeCache as exc:  # asked for explicitly: an error, not a fallback
        raise UserError(str(exc)) from None
    except cache.EngineUnavailable as exc:
        click.echo(
            f"aros-bench: warning: {exc}; Pb will be evaluated with casadi's SX virtual machine", err=True
        )
        return
    counts = sorted({count for _, count in wanted})
    shown = ", ".join(str(c) for c in counts[:-1]) + (" and " if len(counts) > 1 else "") + str(counts[-1])
    spent = time.perf_counter() - began
    noun = "objects" if counts != [1] else "object"
    click.echo(f"compiled engine ready for {shown} {noun} in {spent:.1f} s ({cache.cache_dir()})")
