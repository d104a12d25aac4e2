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
@click.option("--force", is_flag=True, help="Overwrite an existing --out file.")
def records_command(run_dir: Path, fmt: str, out: Path | None, force: bool) -> None:
    """Export a run's records as CSV or Parquet."""
    from ..store.reading import read_run_records
    from ..store.records import write_csv, write_parquet
    from ..store.targets import RUN_TABLES, check_target

    count = len(read_run_records(run_dir))  # bad input (no run, no records, two sweeps in one) first
    target = out or run_dir / f"records.{fmt}"
    check_target(target, force=force, own_defaults=[run_dir / name for name in RUN_TABLES], run_dir=run_dir)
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
