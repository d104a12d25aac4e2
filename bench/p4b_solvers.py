"""Time model build, compile and solve of P4b at Δ = 0.025 for each available solver, in one run.

    .venv/bin/python bench/p4b_solvers.py [--solver NAME ...] [--repeats 3] [--time-limit 30]

Prints CPU seconds (median of the repeats) and each figure as a ratio to ipopt's solve, row by
row as they finish: the machine is shared, so only ratios measured side by side mean much.
Each solve runs in a worker process as in a sweep (killed at its wall-clock limit, memory capped).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.pyomo_model import build_model
from aros_bench.nlp.engine import compile_instance
from aros_bench.nlp.prepared import Prepared, remember_prepared
from aros_bench.solvers import registry
from aros_bench.solvers.registry import solver_options
from aros_bench.sweep.jobs import Job, SweepContext, solve_isolated


def row(label: str, cpu: float, reference: float | None, status: str = "", objective: str = "") -> None:
    ratio = f"{cpu / reference:8.2f}" if reference else "       -"
    print(f"{label:32} {cpu:9.3f} {ratio}  {status:19} {objective}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--problem", default="P4b")
    parser.add_argument("--dt", type=float, default=0.025)
    parser.add_argument("--solver", action="append", default=None)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--time-limit", type=float, default=30.0)
    args = parser.parse_args()

    scene, part = resolve_scene(args.problem, None, None)
    instance = resolve_instance(scene, part, args.dt)
    builds, compiles = [], []
    for _ in range(args.repeats):
        began = time.process_time()
        problem = build_model(instance)
        built = time.process_time()
        nlp = compile_instance(problem)
        builds.append(built - began)
        compiles.append(time.process_time() - built)
    prepared = Prepared(instance, problem, nlp, builds[-1] + compiles[-1])
    remember_prepared(prepared)  # the jobs below solve this one, not one prepared again
    context = SweepContext("bench", 1, Path(tempfile.mkdtemp(prefix="aros-bench-")))
    names = args.solver or [n for n in registry.names() if registry.get(n).available()[0]]
    if "ipopt" in names:  # the reference for the ratios goes first
        names.remove("ipopt")
        names.insert(0, "ipopt")
    print(
        f"{args.problem} dt={args.dt:g}  M={problem.M}  rows to solver={nlp.m}  repeats={args.repeats}  "
        f"time limit {args.time_limit:g} s  engine {nlp.engine}"
    )
    print(f"{'step':32} {'CPU s':>9} {'÷ ipopt':>8}  {'status':19} objective")
    reference = None
    pending = [
        ("build (Pyomo model)", statistics.median(builds)),
        ("compile (presolve + engine)", statistics.median(compiles)),
    ]
    for name in names:
        options = solver_options(name, {})
        records = [
            solve_isolated(Job(instance, name, options, 0, r, args.time_limit), context)
            for r in range(args.repeats)
        ]
        cpu = statistics.median(r.cpu_s for r in records if r.cpu_s is not None)
        if name == "ipopt":
            reference = cpu
            for label, value in pending:
                row(label, value, reference)
            pending = []
        last = records[-1]
        objective = f"{last.objective:.6f}" if last.objective is not None else "-"
        row(f"solve: {name}", cpu, reference, last.status, objective)
        if last.eval_s is not None and last.solver_s is not None:
            row(f"  in our callbacks / {name}", last.eval_s, reference, f"solver {last.solver_s:.3f} s")
    for label, value in pending:
        row(label, value, reference)


if __name__ == "__main__":
    main()
