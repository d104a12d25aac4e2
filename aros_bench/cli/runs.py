"""`aros-bench list runs [--under DIR]`: the runs under a folder, each with its date, what it solved,
how many records and how they ended — to find one's own runs again without opening files."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

from ..errors import UserError
from ..store.reading import read_records
from ..store.records import RECORDS_JSONL

RUN_COLUMNS = ["run", "date", "records", "problems", "solvers", "statuses"]


def run_rows(under: Path) -> list[dict]:
    """One row per folder below `under` (itself included) that holds records, sorted by path."""
    if not under.is_dir():
        raise UserError(f"no folder {under}")
    rows = []
    for jsonl in sorted(under.rglob(RECORDS_JSONL)):
        records = read_records(jsonl.parent, warn=lambda text: None)
        if not records:
            continue
        statuses = Counter(str(r.get("status")) for r in records)
        dates = sorted(str(r.get("timestamp", ""))[:10] for r in records)
        rows.append(
            {
                "run": str(jsonl.parent),
                "date": dates[0] if dates[0] == dates[-1] else f"{dates[0]}…{dates[-1]}",
                "records": len(records),
                "problems": len({r.get("problem") for r in records}),
                "solvers": len({r.get("solver") for r in records}),
                "statuses": ", ".join(f"{status} {n}" for status, n in sorted(statuses.items())),
            }
        )
    return rows
