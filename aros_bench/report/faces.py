"""Records that contradict themselves on their face, which `aros-bench verify` would reject: a
table refuses them (one line naming the record) rather than print an impossible state, such as
"Collision-free no / Certified yes" or a fixed-grid column with an adaptive record's M."""

from __future__ import annotations

from collections import Counter, defaultdict

from ..errors import UserError
from ..judge.record_view import Records, RecordView, views
from .cells import distinguish_scenes, paper_records


def _own(record: RecordView) -> str | None:
    """What contradicts itself within one record (None: nothing)."""
    if record.certified is True and record.collision_free is False:
        return "certified true but collision_free false (a certificate proves more than the dense check)"
    if record.status == "optimal" and record.part == "b" and record.collision_free is None:
        return "status optimal on a Pb without collision_free (every judged Pb has its dense check)"
    if record.fixed and any(record.get(k) is not None for k in ("rounds", "working_set", "rows_final")):
        return "grid fixed but the adaptive loop's rounds, working_set or rows_final are set"
    return None


def _column_ms(records: list[RecordView]) -> list[tuple[str, str]]:
    """(record, why) for each record whose M is not its Tables 1–2 column's (the M most have)."""
    columns: dict[tuple, list[RecordView]] = defaultdict(list)
    for record in distinguish_scenes(paper_records(records)):
        columns[(record.part, record.problem, record.dt)].append(record)
    found = []
    for members in columns.values():
        column_m = Counter(r.get("M") for r in members).most_common(1)[0][0]
        for record in members:
            if record.get("M") != column_m:
                found.append(
                    (record.name, f"M {record.get('M')} in a column whose records have M {column_m}")
                )
    return found


def refuse_contradictions(records: Records) -> None:
    """UserError naming the first record that contradicts itself or its column."""
    records = views(records)
    for record in records:
        why = _own(record)
        if why:
            raise UserError(f"record {record.name}: {why}; aros-bench verify rejects it, so no table")
    for label, why in _column_ms(records):
        raise UserError(f"record {label}: {why}; aros-bench verify rejects it, so no table")
