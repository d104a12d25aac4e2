"""Records that contradict themselves on their face, which `aros-bench verify` would reject: a
table refuses them (one line naming the record) rather than print an impossible state, such as
"Collision-free no / Certified yes" or a fixed-grid column with an adaptive record's M."""

from __future__ import annotations

from collections import Counter, defaultdict

from ..errors import UserError
from .cells import distinguish_scenes, paper_records


def _label(record: dict) -> str:
    dt = record.get("dt")
    grid = f" dt={dt:g}" if record.get("part") == "b" and isinstance(dt, int | float) else ""
    grid += " adaptive" if record.get("grid") == "adaptive" else ""
    copy = f" perturbation {record['perturbation']}" if record.get("perturbation") is not None else ""
    start = f"start {record.get('start')}{copy} repeat {record.get('repeat')}"
    return f"{record.get('problem')}{grid} {record.get('solver')} {start}"


def _own(record: dict) -> str | None:
    """What contradicts itself within one record (None: nothing)."""
    if record.get("certified") is True and record.get("collision_free") is False:
        return "certified true but collision_free false (a certificate proves more than the dense check)"
    if (
        record.get("status") == "optimal"
        and record.get("part") == "b"
        and record.get("collision_free") is None
    ):
        return "status optimal on a Pb without collision_free (every judged Pb has its dense check)"
    fixed = (record.get("grid") or "fixed") == "fixed"
    if fixed and any(record.get(k) is not None for k in ("rounds", "working_set", "rows_final")):
        return "grid fixed but the adaptive loop's rounds, working_set or rows_final are set"
    return None


def _column_ms(records: list[dict]) -> list[tuple[str, str]]:
    """(record, why) for each record whose M is not its Tables 1–2 column's (the M most have)."""
    columns: dict[tuple, list[dict]] = defaultdict(list)
    for record in distinguish_scenes(paper_records(records)):
        dt = record.get("dt") if record.get("part") == "b" else None
        columns[(record.get("part"), record.get("problem"), dt)].append(record)
    found = []
    for members in columns.values():
        column_m = Counter(r.get("M") for r in members).most_common(1)[0][0]
        for record in members:
            if record.get("M") != column_m:
                found.append(
                    (_label(record), f"M {record.get('M')} in a column whose records have M {column_m}")
                )
    return found


def refuse_contradictions(records: list[dict]) -> None:
    """UserError naming the first record that contradicts itself or its column."""
    for record in records:
        why = _own(record)
        if why:
            raise UserError(f"record {_label(record)}: {why}; aros-bench verify rejects it, so no table")
    for label, why in _column_ms(records):
        raise UserError(f"record {label}: {why}; aros-bench verify rejects it, so no table")
