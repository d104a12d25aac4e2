"""The (instance, start) pairs behind the performance profiles, the shifted geometric mean and
`compare`: records → one outcome per (solver, instance, start).

Decisions (docs/harness.md, "Profiles, SGM and compare"):
- An instance is (problem, Δ, grid): every Pa problem (Δ None, grid "fixed") and every Pb at each Δ
  of the run on each grid it ran on, a fixed grid or the adaptive exchange method (Δ = the grid it
  started from). A pair is (instance, start).
- Perturbed copies of start 0 (`perturbation` not null) are left out: they feed the stability
  statistic, not the profiles. Problems that share a name but not a scene file are told apart as the
  tables do (`cells.distinguish_scenes`).
- Repeats: an outcome takes the status and objective of the first repeat (by `repeat`) with the best
  cell kind, as the tables do (`RecordView.kind`, judge/record_view.py), and the median `cpu_s` over the
  repeats that report one; `time_limit_s` is the largest of its repeats' (null when none carries one).
- Solved = `RecordView.solved` of the repeat shown (judge/record_view.py's SOLVED_RULE): status optimal,
  with its point, and — every Pb, fixed or adaptive — collision-free on the dense check between grid
  points (`collision_free` true). A Pb that is optimal on its grid but collides (the tables' °) is a
  failure; adaptive records are certified in continuous time and must be collision-free too.
- Absent = the status class absent (not_installed, skipped); a solver with no record of a pair is
  absent there too.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass

from ..judge.record_view import (
    WITH_NUMBER,
    InstanceId,
    Records,
    RecordView,
    instance_label,
    shown_repeat,
    views,
)
from ..store.records import CLASS_OF, StatusClass
from .cells import distinguish_scenes, solver_order

PairKey = tuple[InstanceId, int]  # (instance, start)


@dataclass(frozen=True)
class PairOutcome:
    """One solver on one (instance, start): its repeats taken together."""

    solver: str
    instance: InstanceId
    start: int
    status: str
    kind: int  # cells' cell kind of the repeat shown
    objective: float | None  # as the tables show it (None for †, ‡ and a bare #)
    cpu_s: float | None  # median over repeats
    time_limit_s: float | None  # the limit the solve ran under (largest over repeats)
    repeats: int
    shown: RecordView  # the repeat whose status, kind and objective the outcome takes
    perturbation: int | None = None  # a perturbed copy of start 0 (only from `every_outcome`)

    @property
    def pair(self) -> PairKey:
        return (self.instance, self.start)

    @property
    def solved(self) -> bool:
        return self.shown.solved

    @property
    def status_class(self) -> StatusClass:
        return CLASS_OF.get(self.status, StatusClass.FAILED)

    @property
    def absent(self) -> bool:
        return self.status_class == StatusClass.ABSENT


def unperturbed(records: Records) -> list[RecordView]:
    """The records of the pairs: perturbed copies of start 0 left out."""
    return [r for r in views(records) if r.unperturbed]


def _outcome(
    solver: str, instance: InstanceId, start: int, repeats: list[RecordView], perturbation: int | None = None
) -> PairOutcome:
    chosen, cpu_s = shown_repeat(repeats)
    kind = chosen.kind
    limits = [r.time_limit_s for r in repeats if r.time_limit_s is not None]
    return PairOutcome(
        solver=solver,
        instance=instance,
        start=start,
        status=chosen.status,
        kind=kind,
        objective=chosen.verifiable_objective if kind in WITH_NUMBER else None,
        cpu_s=cpu_s,
        time_limit_s=max(limits) if limits else None,
        repeats=len(repeats),
        shown=chosen,
        perturbation=perturbation,
    )


Group = tuple[str, InstanceId, int, int | None]  # (solver, instance, start, perturbation)


def _groups(records: Records) -> tuple[dict[Group, list[RecordView]], dict[str, int]]:
    """The records of each (solver, instance, start, perturbation), and each solver's rank in the
    tables' order."""
    groups: dict[Group, list[RecordView]] = defaultdict(list)
    for record in distinguish_scenes(records):
        groups[(record.solver, record.instance, record.start, record.perturbation)].append(record)
    rank = {s: i for i, s in enumerate(solver_order(key[0] for key in groups))}
    return groups, rank


def outcomes(records: Records, start: int | None = None) -> dict[tuple[str, PairKey], PairOutcome]:
    """{(solver, (instance, start)): outcome} of every unperturbed record (of one start, if given),
    in pair order, then the tables' solver order."""
    groups, rank = _groups(unperturbed(records))
    keys = [key for key in groups if start is None or key[2] == start]
    ordered = sorted(keys, key=lambda key: (pair_sort_key((key[1], key[2])), rank[key[0]]))
    return {(s, (inst, k)): _outcome(s, inst, k, groups[(s, inst, k, None)]) for s, inst, k, _ in ordered}


def every_outcome(
    records: Records,
) -> dict[tuple[str, InstanceId], dict[tuple[int, int | None], PairOutcome]]:
    """{(solver, instance): {(start, perturbation): outcome}} of every record, perturbed copies of
    start 0 included (the stability statistic, report/stats.py), in the order of `outcomes`."""
    groups, rank = _groups(records)
    found: dict[tuple[str, InstanceId], dict[tuple[int, int | None], PairOutcome]] = {}
    for solver, instance, start, copy in sorted(
        groups, key=lambda key: (instance_sort_key(key[1]), rank[key[0]], key[2], key[3] or 0)
    ):
        outcome = _outcome(solver, instance, start, groups[(solver, instance, start, copy)], copy)
        found.setdefault((solver, instance), {})[(start, copy)] = outcome
    return found


# ------------------------------------------------------------------------------------ order, labels


def _natural(text: str) -> list:
    return [(1, int(p), "") if p.isdigit() else (0, 0, p) for p in re.split(r"(\d+)", text)]


def instance_sort_key(instance: InstanceId) -> tuple:
    """Pa first, then Pb (the tables' order); problems in natural order; fixed grids (Δ descending)
    before the adaptive one, as Table 3 has them."""
    problem, dt, grid = instance
    return (dt is not None, _natural(problem), grid != "fixed", grid, -(dt or 0.0))


def pair_sort_key(pair: PairKey) -> tuple:
    return (instance_sort_key(pair[0]), pair[1])


def pair_label(pair: PairKey, sep: str = " ") -> str:
    instance, start = pair
    return instance_label(instance, sep) + (f"{sep}start {start}" if start else "")


def _starts_text(starts: list[int]) -> str:
    if len(starts) == 1:
        return f"start {starts[0]}"
    if starts == list(range(starts[0], starts[-1] + 1)):
        return f"starts {starts[0]}–{starts[-1]}"
    return "starts " + ", ".join(str(s) for s in starts)


def pairs_summary(records: Records, pairs: list[PairKey] | None = None) -> str:
    """What the pairs are, and how many: "48 (instance, start) pairs — 48 instances (problem, Δ, grid;
    36 on fixed grids, 12 adaptive) at start 0; perturbed copies of start 0 left out"."""
    records = views(records)
    if pairs is None:
        pairs = list(dict.fromkeys(pair for _, pair in outcomes(records)))
    instances = list(dict.fromkeys(instance for instance, _ in pairs))
    adaptive = sum(grid == "adaptive" for _, _, grid in instances)
    starts = sorted({start for _, start in pairs})
    grids = f"; {len(instances) - adaptive} on fixed grids, {adaptive} adaptive" if adaptive else ""
    text = (
        f"{len(pairs)} (instance, start) pair{'s' * (len(pairs) != 1)} — {len(instances)} "
        f"instance{'s' * (len(instances) != 1)} (problem, Δ, grid{grids})"
    )
    if starts:
        text += f" at {_starts_text(starts)}"
    perturbed = len(records) - len(unperturbed(records))
    left_out = f" ({perturbed} record{'s' * (perturbed != 1)})" if perturbed else ""
    return text + f"; perturbed copies of start 0 left out{left_out}"
