"""Dual bounds are claims (docs/global.md): each is checked against every verified feasible point of
the same instance in the run. A bound above the lowest verified objective, beyond BOUND_REL_TOL, is
contradicted: the record says so (`bound_contradicted`), `verify` lists it, and no table prints it
as proven."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from ..store.files import write_text_atomic
from ..store.records import RECORDS_JSONL, clean, number_or_none
from .record_view import Records, RecordView, views

BOUND_REL_TOL = 1e-6  # a dual bound may exceed a verified objective by this much (relative)


@dataclass(frozen=True)
class Contradiction:
    record: RecordView  # the record whose dual bound is contradicted
    bound: float
    objective: float  # the lowest verified objective of its instance in the run …
    point: RecordView  # … and the record that holds it

    def line(self) -> str:
        return (
            f"{self.record.name}: dual bound {self.bound:.9g} is above the verified objective "
            f"{self.objective:.9g} of {self.point.name}: the bound is contradicted, not proven"
        )


def best_verified(verified: Records) -> dict[tuple, tuple[float, RecordView]]:
    """(instance, scene contents) → the lowest objective among verified feasible points, and its record."""
    best: dict[tuple, tuple[float, RecordView]] = {}
    for view in views(verified):
        f = view.verifiable_objective
        key = (view.instance, view.scene_sha256)
        if view.feasible_point and f is not None and (key not in best or f < best[key][0]):
            best[key] = (f, view)
    return best


def contradictions(records: Records, verified: Records) -> list[Contradiction]:
    """Every record's dual bound that a verified point of its instance refutes."""
    best = best_verified(verified)
    found = []
    for view in views(records):
        bound = number_or_none(view.get("dual_bound"))
        known = best.get((view.instance, view.scene_sha256))
        if bound is None or known is None:
            continue
        f, point = known
        if bound > f + BOUND_REL_TOL * max(1.0, abs(f)):
            found.append(Contradiction(view, bound, f, point))
    return found


def contradicted_flags(records: list[dict]) -> list[bool | None]:
    """`bound_contradicted` for each record, the run's own judgements taken as verified (they are
    ours: `verify` re-checks them and the flags with them): true, or None (no contradiction)."""
    hit = {id(c.record.raw) for c in contradictions(records, records)}
    return [True if id(record) in hit else None for record in records]


def mark_contradicted(out_dir: Path) -> int:
    """Set `bound_contradicted` in a run's records.jsonl (rewritten atomically, only when a flag
    changes); the number of contradicted bounds. A sweep calls it once, when it ends."""
    path = Path(out_dir) / RECORDS_JSONL
    lines = path.read_text(encoding="utf-8").splitlines() if path.is_file() else []
    parsed: list[dict | None] = []
    for line in lines:
        try:
            value = json.loads(line)
        except json.JSONDecodeError:
            value = None  # a line cut short is left as it is (the readers skip it and say so)
        parsed.append(value if isinstance(value, dict) else None)
    records = [r for r in parsed if r is not None]
    flags = dict(zip(map(id, records), contradicted_flags(records), strict=True))
    changed = False
    for record in records:
        flag = flags[id(record)]
        if "bound_contradicted" in record and record["bound_contradicted"] != flag:
            record["bound_contradicted"], changed = flag, True
    if changed:
        pairs = zip(lines, parsed, strict=True)
        text = [line if r is None else json.dumps(clean(r), allow_nan=False) for line, r in pairs]
        write_text_atomic(path, "\n".join(text) + "\n")
    return sum(1 for flag in flags.values() if flag)
