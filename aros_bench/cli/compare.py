"""The `compare` command (registered in cli/app.py): `aros-bench compare RUN_A RUN_B [--format
markdown|csv|latex] [--json]`.

Prints report/compare.py's rows — per (problem, Δ, grid, solver) at start 0: status class A → B,
objectives and their difference, CPU ratio B/A, rows in one run only — as a table on stdout, or as
JSON lines with --json; the one-line summary goes to stderr. Exit 0 whatever changed (a diff, not a
gate). Bad input — a missing run directory, one without records, an unknown --format — is one line
on stderr and exit 2 (UserError and click's usage errors, through cli.app.main).
"""

from __future__ import annotations

from pathlib import Path

import click

from .options import kept_records, record_filters
from .output import emit_json


@click.command("compare")
@click.argument("run_a", type=click.Path(path_type=Path))
@click.argument("run_b", type=click.Path(path_type=Path))
@click.option(
    "--format", "fmt", type=click.Choice(["markdown", "csv", "latex"]), default="markdown", show_default=True
)
@click.option("--json", "as_json", is_flag=True, help="JSON lines on stdout, one per row.")
@record_filters
def compare_command(run_a: Path, run_b: Path, fmt: str, as_json: bool, only_problems, only_solvers) -> None:
    """What changed between two runs, per (instance, solver) at start 0: status class, objective, CPU."""
    from ..report.compare import as_dicts, compare_runs, render, summary
    from ..store.reading import read_run_records

    records_a = kept_records(read_run_records(run_a), only_problems, only_solvers)
    records_b = kept_records(read_run_records(run_b), only_problems, only_solvers)
    rows = compare_runs(records_a, records_b)
    if as_json:
        emit_json(as_dicts(rows))
    else:
        click.echo(render(rows, fmt, names=(str(run_a), str(run_b))), nl=False)
    click.echo(summary(rows), err=True)
