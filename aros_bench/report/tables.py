"""The tables of one run's records, looked up by key (`aros-bench table RUN --table KEY`):

| key | table | spec |
|---|---|---|
| 1-2 (the default) | the paper's Tables 1 and 2, those with records | paper_tables.TABLES_1_2 |
| 1, 2 | Table 1 (Pa), Table 2 (Pb) | paper_tables.TABLE_1, TABLE_2 |
| 3 | Pb in continuous time | table3.TABLE3 |
| stats | the verdicts over starts and perturbed copies (Table 4) | table4.TABLE4 |
| motion | the motion metrics | motion_table.MOTION |
| global | Pa's best verified objective, best bound and gap (docs/global.md) | global_table.GLOBAL |
| robots | each robot's SGM, rank and solved pairs side by side, with coin-flip rates | robots_table.ROBOTS |

Every one is a `RecordTable` (report/spec.py): `render` refuses a run with contradictions, looks
the table up, builds its model from the records (read once) and writes the format asked for.
`compare` and the shifted geometric mean are tables of the same protocol with other inputs
(report/compare.py, report/sgm.py).
"""

from __future__ import annotations

from typing import Any

from ..judge.record_view import Records, views
from .faces import refuse_contradictions
from .global_table import GLOBAL
from .motion_table import MOTION
from .paper_tables import TABLE_1, TABLE_2, TABLES_1_2
from .robots_table import ROBOTS
from .spec import RecordTable, check_format
from .table3 import TABLE3
from .table4 import TABLE4

TABLES: dict[str, RecordTable[Any]] = {
    spec.key: spec for spec in (TABLES_1_2, TABLE_1, TABLE_2, TABLE3, TABLE4, MOTION, GLOBAL, ROBOTS)
}
DEFAULT = TABLES_1_2.key


def table_key(table: int | str | None) -> str:
    """The registry's key of a table asked for (None: Tables 1 and 2)."""
    return DEFAULT if table is None else str(table)


def table_spec(table: int | str | None) -> RecordTable[Any]:
    spec = TABLES.get(table_key(table))
    if spec is None:
        known = ", ".join(key for key in TABLES if key != DEFAULT)
        raise ValueError(f"unknown table {table!r}: use one of {known}, or None (1 and 2)")
    return spec


def starts_refusal(table: int | str | None, starts: str) -> str | None:
    """Why `--starts best` does not go with this table (None when it does): Table 3 is start 0's,
    the statistics and the motion table have every start already."""
    spec = TABLES.get(table_key(table))
    if spec is None or spec.starts_refusal is None or starts == "first":
        return None
    return f"--table {table} {spec.starts_refusal}: leave out --starts best"


def render(
    records: Records, table: int | str | None = None, fmt: str = "markdown", starts: str = "first"
) -> str:
    """Table 1 and/or Table 2 (None = both, Table 1 first), Table 3 (continuous time), the verdict
    statistics ("stats", Table 4) or the motion metrics ("motion"), as markdown, csv or latex."""
    check_format(fmt)
    refusal = starts_refusal(table, starts)
    if refusal:
        raise ValueError(refusal)
    records = views(records)  # read once, for the table below
    refuse_contradictions(records)
    spec = table_spec(table)
    return spec.render(fmt, spec.build(records, starts))
