"""Time model build, compile and solve of P4b at Δ = 0.025 for each available solver, in one run.

    .venv/bin/python bench/p4b_solvers.py [--solver NAME ...] [--repeats 3]

Prints absolute CPU seconds (median of the repeats) and each figure as a ratio to ipopt's solve,
since the machine is shared and only ratios measured side by side mean much.
"""

from __future__ import annotations

import argparse
import statistics
import time

from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.pyomo_model import build_model
from aros_bench.nlp.compiled import compile_model
from aros_bench.runner import Prepared, solve_one
from aros_bench.solvers import registry


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", default="P4b")
    parser.add_argument("--dt", type=float, default=0.025)
    parser.add_argument("--solver", action="append", default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=120.0)
    args = parser.parse_args()

    scene, part = resolve_scene(args.problem, None, None)
    instance = resolve_instance(scene, part, args.dt)
    builds, compiles = [], []
    for _ in range(args.repeats):
        began = time.process_time()
        problem = build_model(instance)
        built = time.process_time()
        nlp = compile_model(problem.model, instance.name)
        builds.append(built - began)
        compiles.append(time.process_time() - built)
    prepared = Prepared(instance, problem, nlp, builds[-1] + compiles[-1])
    names = args.solver or [n for n in registry.names() if registry.get(n).available()[0]]
    rows = [
        ("build (Pyomo model)", statistics.median(builds), "", ""),
        ("compile (presolve + casadi)", statistics.median(compiles), "", ""),
    ]
    for name in names:
        records = [
            solve_one(prepared, name, {}, args.time_limit, "bench", repeat=r) for r in range(args.repeats)
        ]
        cpu = statistics.median(r.cpu_s for r in records if r.cpu_s is not None)
        last = records[-1]
        objective = f"{last.objective:.6f}" if last.objective is not None else "-"
        rows.append((f"solve: {name}", cpu, last.status, objective))
    reference = next((cpu for label, cpu, *_ in rows if label == "solve: ipopt"), None)
    print(f"{args.problem} dt={args.dt:g}  M={problem.M}  rows to solver={nlp.m}  repeats={args.repeats}")
    print(f"{'step':32} {'CPU s':>9} {'÷ ipopt':>8}  {'status':18} objective")
    for label, cpu, status, objective in rows:
        ratio = f"{cpu / reference:8.2f}" if reference else "       -"
        print(f"{label:32} {cpu:9.3f} {ratio}  {status:18} {objective}")


if __name__ == "__main__":
    main()
