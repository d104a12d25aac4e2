"""One tree's side of bench/continuous_targets.py: run in a child with that tree first on
PYTHONPATH; prints one JSON line per (problem, solver) measurement.

    python bench/continuous_child.py REPEATS PROBLEM[,…] SOLVER[,…]

Per problem and solver: the adaptive exchange method from Δ = 0.1 (start 0, 60 s), `repeats` times,
keeping the repeat with the least planning CPU; and the fixed Δ = 0.025 solve's `cpu_s` (least of
`repeats`). Planning CPU is the record's `plan_s` where the tree writes it; on a tree from before
`plan_s` it is `cpu_s + check_s` less the final judgement, re-timed here (median of 3): the same
quantity, what the loop alone spent.
"""

from __future__ import annotations

import json
import statistics
import sys
import time

import numpy as np

try:  # this tree's layout, else the layout before the harness was split (2ce1d2f)
    from aros_bench.judge.independent import verify_point
    from aros_bench.judge.solve import solve_one
    from aros_bench.nlp.prepared import prepare
except ImportError:
    from aros_bench.harness.prepare import prepare  # type: ignore[no-redef]
    from aros_bench.harness.solve import solve_one  # type: ignore[no-redef]
    from aros_bench.harness.verify import verify_point  # type: ignore[no-redef]
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.margins import RowKey
from aros_bench.solvers import registry

TIME_LIMIT_S = 60.0


def judgement_s(prepared, record) -> float:
    """The final judgement of an adaptive record, re-timed: every row, dense check, certificate."""
    working = [RowKey(float(t), int(s), str(o)) for t, s, o in record.working_set or []]
    theta = np.asarray(record.x, dtype=float)
    spent = []
    for _ in range(3):
        began = time.process_time()
        verify_point(prepared.instance, theta, working, np.array(record.instants))
        spent.append(time.process_time() - began)
    return statistics.median(spent)


def plan_s(prepared, record) -> float | None:
    if getattr(record, "plan_s", None) is not None:
        return float(record.plan_s)
    if record.cpu_s is None or record.x is None:
        return None
    return float(record.cpu_s) + float(record.check_s or 0.0) - judgement_s(prepared, record)


def measure(problem: str, solver: str, repeats: int) -> dict:
    scene = resolve_scene(problem, None, None)[0]
    adaptive = prepare(resolve_instance(scene, "b", 0.1))
    fixed = prepare(resolve_instance(scene, "b", 0.025))
    best, best_plan = None, None
    for _ in range(repeats):
        record = solve_one(adaptive, solver, None, TIME_LIMIT_S, "bench", grid="adaptive")
        plan = plan_s(adaptive, record)
        if best is None or (plan is not None and (best_plan is None or plan < best_plan)):
            best, best_plan = record, plan
    fixed_cpus = [solve_one(fixed, solver, None, TIME_LIMIT_S, "bench").cpu_s for _ in range(repeats)]
    fixed_cpu = min((v for v in fixed_cpus if v is not None), default=None)
    return {
        "problem": problem,
        "solver": solver,
        "status": str(best.status),
        "certified": best.certified,
        "objective": best.objective,
        "plan_s": best_plan,
        "cpu_s": best.cpu_s,
        "rounds": best.rounds,
        "rows_final": best.rows_final,
        "fixed_025_cpu_s": fixed_cpu,
    }


def main() -> None:
    repeats, problems, solvers = int(sys.argv[1]), sys.argv[2].split(","), sys.argv[3].split(",")
    for solver in solvers:
        ok, why = registry.get(solver).available()
        if not ok:
            print(json.dumps({"solver": solver, "unavailable": why}), flush=True)
            continue
        for problem in problems:
            print(json.dumps(measure(problem, solver, repeats)), flush=True)


if __name__ == "__main__":
    main()
