"""Issue 12's targets, side by side, from one run of configs/continuous.toml.

    .venv/bin/aros-bench bench --config configs/continuous.toml --out results/continuous -j 2
    .venv/bin/python bench/continuous_targets.py [RUN]   # default results/continuous

For each Pb and each of ipopt, uno-filtersqp and nlopt-slsqp it prints:
- whether the adaptive answer is certified;
- its objective over the same solver's fixed Δ = 0.005 objective (target ≤ 1.005);
- its cpu_s + check_s over that solver's fixed Δ = 0.025 cpu_s (target ≤ 1).

The adaptive `check_s` holds the loop's own scans and certificates and the final judgement (every
row, the dense check, the certificate again). The judgement is re-timed here from the record
(median of 3), so the last column shows the method alone: (cpu_s + check_s − judgement) over the
same fixed cpu_s.

Then, per problem, the fastest certified record of any solver and grid (cpu_s + check_s; the aim
is ≤ 0.1 s). Ratios only: the machine is shared.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from aros_bench.judge.independent import verify_point
from aros_bench.models.certificate import certify
from aros_bench.models.margins import RowKey
from aros_bench.report.lookup import record_instance
from aros_bench.store.reading import read_run_records

SOLVERS = ("ipopt", "uno-filtersqp", "nlopt-slsqp")
AIM_S = 0.1


def _find(records: list[dict], problem: str, solver: str, grid: str, dt: float) -> dict | None:
    for record in records:
        if (
            record["problem"] == problem
            and record["solver"] == solver
            and (record.get("grid") or "fixed") == grid
            and abs(float(record["dt"]) - dt) < 1e-9
            and record["start"] == 0
        ):
            return record
    return None


def _ratio(top: float | None, bottom: float | None) -> str:
    if top is None or bottom is None or bottom <= 0:
        return "—"
    return f"{top / bottom:.2f}"


def _cost(record: dict | None) -> float | None:
    if record is None or record.get("cpu_s") is None:
        return None
    return float(record["cpu_s"]) + float(record.get("check_s") or 0.0)


def judgement_s(record: dict) -> float:
    """CPU of the final judgement of an adaptive record, re-timed: rows, dense check, certificate."""
    instance, theta_b = record_instance(record)
    working = [RowKey(float(t), int(s), str(o)) for t, s, o in record["working_set"]]
    spent = []
    for _ in range(3):
        began = time.process_time()
        verify_point(instance, theta_b, working)
        certify(instance, theta_b, np.array(record["instants"]))
        spent.append(time.process_time() - began)
    return statistics.median(spent)


def main(run: Path) -> None:
    records = read_run_records(run)
    problems = sorted({r["problem"] for r in records if r["part"] == "b"})
    print(
        "problem solver         certified  f_adaptive/f(Δ=0.005)  (cpu+check)/cpu(Δ=0.025)"
        "  without the judgement"
    )
    for problem in problems:
        for solver in SOLVERS:
            adaptive = _find(records, problem, solver, "adaptive", 0.1)
            fine = _find(records, problem, solver, "fixed", 0.005)
            middle = _find(records, problem, solver, "fixed", 0.025)
            if adaptive is None:
                continue
            f_fine = fine.get("objective") if fine and fine["status"] == "optimal" else None
            fixed_cpu = middle.get("cpu_s") if middle else None
            cost = _cost(adaptive)
            method = cost - judgement_s(adaptive) if cost is not None and adaptive.get("x") else None
            print(
                f"{problem:7} {solver:14} {adaptive.get('certified')!s:10} "
                f"{_ratio(adaptive.get('objective'), f_fine):>21}  "
                f"{_ratio(cost, fixed_cpu):>24}  {_ratio(method, fixed_cpu):>21}"
            )
    print()
    print("problem  fastest certified (cpu_s + check_s)            distance to 0.1 s")
    for problem in problems:
        certified = [
            r for r in records if r["problem"] == problem and r.get("certified") and _cost(r) is not None
        ]
        if not certified:
            print(f"{problem:8} none certified")
            continue
        best = min(certified, key=lambda r: _cost(r) or 0.0)
        grid = "adaptive" if best.get("grid") == "adaptive" else f"Δ={best['dt']:g}"
        cost = _cost(best) or 0.0
        print(f"{problem:8} {best['solver']:14} {grid:10} {cost:.3f} s  ×{cost / AIM_S:.1f} of the aim")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/continuous"))
