"""What commands print on stdout: JSON lines (the records' own form) or a plain aligned table."""

from __future__ import annotations

import json

import click


def emit_json(rows: list[dict]) -> None:
    """One JSON object per line, never NaN."""
    for row in rows:
        click.echo(json.dumps(row, allow_nan=False))


def emit_table(rows: list[dict], columns: list[str]) -> None:
    """Columns left-aligned to their widest cell; None prints as empty."""
    cells = [[("" if r[c] is None else str(r[c])) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    click.echo("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)).rstrip())
    for row in cells:
        click.echo("  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip())
