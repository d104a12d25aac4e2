"""`aros-bench scenes generate`: a suite of random scenes with their reference final postures
(sweep/suite.py keeps or rejects the candidates; problem/generate.py draws them)."""

from __future__ import annotations

from pathlib import Path

import click


@click.group("scenes")
def scenes_command() -> None:
    """Scene suites: random scenes in the packaged schema, each with its [reference]."""


@scenes_command.command("generate")
@click.option("--n", "count", type=int, required=True, help="Scenes to keep (1 … 10 000).")
@click.option("--seed", type=int, required=True, help="Seed of numpy.random.default_rng (≥ 0).")
# not options.path_option: with click 8.5 an explicit default=None makes `required` a no-op
@click.option(
    "--out", type=click.Path(path_type=Path), required=True, help="Folder for s000.toml … and README.md."
)
@click.option("--force", is_flag=True, help="Replace the scenes (sNNN.toml) of a folder that is not empty.")
@click.option(
    "--robot",
    default="aros",
    show_default=True,
    help="The robot (file stem) the scenes are for: aros, panda.",
)
def generate_command(count: int, seed: int, out: Path, force: bool, robot: str) -> None:
    """Draw scenes until N have an optimal reference Pa solve (ipopt, 16 starts); write them all
    at the end, with the rejected candidates counted per reason on stderr."""
    from ..sweep.suite import check_request, draw_suite, write_suite

    check_request(count, seed, out, force, robot)
    suite = draw_suite(count, seed, out, lambda line: click.echo(line, err=True), robot)
    write_suite(suite, out, shown=out)
    click.echo(suite.summary(out), err=True)
