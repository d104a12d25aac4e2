"""Which baseline rows may pin their objective: those whose solve is stable (issue 21).

A row's reference is its start 0 under this machine's own OpenBLAS kernel. It is stable when every
other observation of the same (problem, N_T, grid, solver) — the perturbed copies of start 0
(±1e−7 rad) and start 0 under the other kernels — has the same status class and an objective within
regress's tolerance of it. A stable row is written `pinned = true`; any other keeps only the set of
classes it was seen in (`pinned = false`) and says why: which observations gave which outcome.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import pandas as pd

from ..errors import UserError
from ..judge.record_view import views
from ..judge.status import CLASS_OF, CLASS_RANK, StatusClass
from .regress import CLASS_SEPARATOR, EXACT_COLUMNS, baseline_rows, moved, row_key, row_label


@dataclass(frozen=True)
class Observation:
    source: str  # the kernel ("Haswell") of a start 0, or "p2" for a perturbed copy (native kernel)
    status: str
    status_class: str
    objective: float | None


def observations(records_by_kernel: dict[str, list[dict]]) -> dict[tuple, list[Observation]]:
    """Every start-0 solve (unperturbed or a perturbed copy, repeat 0) by regress key."""
    found: dict[tuple, list[Observation]] = defaultdict(list)
    for kernel, records in records_by_kernel.items():
        for record in views(records):
            if record.start != 0 or record.repeat != 0:
                continue
            copy = record.perturbation
            source = kernel if copy is None else f"p{copy}"
            status = record.status
            found[row_key(record)].append(
                Observation(source, status, CLASS_OF[status], record.get("objective"))
            )
    return found


def pinned_baseline(native: str, records_by_kernel: dict[str, list[dict]]) -> pd.DataFrame:
    """The baseline rows of the `native` kernel's records, each pinned or not by every kernel's
    observations. Exact columns (M, rows_to_solver, n_vars) must agree everywhere."""
    frame = baseline_rows(records_by_kernel[native])
    _check_exact(records_by_kernel)
    seen = observations(records_by_kernel)
    kernels = ", ".join(records_by_kernel)
    copies = max((r.perturbation or 0 for r in views(records_by_kernel[native])), default=0)
    scope = f"start 0 under {kernels}, {copies} perturbed copies (p1…) under {native}"
    for index, row in frame.iterrows():
        group = seen[row_key(row)]
        reference = next(o for o in group if o.source == native)
        unstable = [o for o in group if _differs(o, reference)]
        if not unstable and len(records_by_kernel) > 1:
            frame.loc[index, ["pinned", "why"]] = [True, f"stable over {scope}"]
            continue
        classes = sorted({o.status_class for o in group}, key=lambda c: CLASS_RANK[StatusClass(c)])
        statuses = sorted({o.status for o in group})
        frame.loc[index, ["status_class", "status"]] = [
            CLASS_SEPARATOR.join(classes),
            CLASS_SEPARATOR.join(statuses),
        ]
        frame.loc[index, ["objective", "pinned", "why"]] = [
            None,
            False,
            _why(group, scope, len(records_by_kernel)),
        ]
    return frame


def _differs(observation: Observation, reference: Observation) -> bool:
    if observation.status_class != reference.status_class:
        return True
    return moved(reference.objective, observation.objective)


def _why(group: list[Observation], scope: str, kernels: int) -> str:
    """'not stable over …: solved 0.135628 (SkylakeX, p1); solved 0.11196 (Haswell, Zen)'."""
    if kernels < 2:
        return f"not shown stable: only one kernel ran ({scope})"
    outcomes: dict[tuple[str, float | None], list[str]] = {}
    for o in group:
        match = next((k for k in outcomes if k[0] == o.status_class and not moved(k[1], o.objective)), None)
        outcomes.setdefault(match or (o.status_class, o.objective), []).append(o.source)
    parts = [
        f"{cls} {'no objective' if f is None else f'{f:.6g}'} ({', '.join(sources)})"
        for (cls, f), sources in outcomes.items()
    ]
    return f"not stable over {scope}: " + "; ".join(parts)


def _check_exact(records_by_kernel: dict[str, list[dict]]) -> None:
    values: dict[tuple, dict[str, set]] = defaultdict(lambda: defaultdict(set))
    for records in records_by_kernel.values():
        for record in views(records):
            for column in EXACT_COLUMNS:
                values[row_key(record)][column].add(record.get(column))
    for key, columns in values.items():
        for column, found in columns.items():
            if len(found) > 1:
                shown = ", ".join(str(v) for v in sorted(found, key=str))
                raise UserError(
                    f"{row_label(key)}: {column} differs between solves ({shown}); it must be exact"
                )
