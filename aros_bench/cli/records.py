"""`aros-bench records RUN --format csv|parquet [--out FILE]`: a run's records as one flat table for
pandas or arrow users — the columns of records.csv (x1…x11, theta_f1…theta_f11; dicts and lists as
JSON text). Default file: RUN/records.csv or RUN/records.parquet."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import UserError
from .options import path_option


@click.command("records")
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option("--format", "fmt", type=click.Choice(["csv", "parquet"]), default="csv", show_default=True)
@path_option("--out", help="The file to write (default RUN/records.csv or RUN/records.parquet).")
def records_command(run_dir: Path, fmt: str, out: Path | None) -> None:
    """Export a run's records as CSV or Parquet."""
    from ..store.reading import read_run_records
    from ..store.records import RECORDS_JSONL, write_csv, write_parquet

    count = len(read_run_records(run_dir))  # bad input (no run, no records, two sweeps in one) first
    target = out or run_dir / f"records.{fmt}"
    if target.is_dir():
        raise UserError(f"--out {target} is a directory; give a file name")
    if target.resolve() == (run_dir / RECORDS_JSONL).resolve():
        raise UserError(f"--out {target} is the run's own {RECORDS_JSONL}; give another file name")
    if fmt == "parquet":
        try:
            import pyarrow  # noqa: F401
        except ImportError:
            raise UserError(
                "--format parquet needs pyarrow: pip install 'aros-bench[parquet]' (make setup does)"
            ) from None
        write_parquet(run_dir, target)
    else:
        write_csv(run_dir, target)
    click.echo(f"{count} records written to {target}", err=True)
