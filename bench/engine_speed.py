"""The evaluation engine before and after issue 11, side by side in one run.

    .venv/bin/python bench/engine_speed.py [--baseline 2655408] [--solver ipopt ...] [--dts 0.1 0.025 0.005]

The old path is the package as it was at --baseline (flat casadi SX, casadi generating each
solver's derivatives, scipy matrices per call), checked out with `git archive` into a temporary
folder; the new path is this tree (compiled one-point engine, warm cache). Every measurement runs in
a fresh process of its own (so peak RSS is that process's), first the old then the new, one after
the other; for each problem and Δ it prints

- preparation: build_s as `prepare` does it (Pyomo model + presolve + engine, or + flat SX and its
  derivative functions before), the part after the Pyomo build, and the process's peak RSS;
- per call, as the solvers call them: g, Jacobian nonzeros, Hessian nonzeros (µs, median of 7 × 20);
- per solver: the solver's setup (build_s − preparation), solve CPU, iterations, CPU per iteration
  and status;

with new/old ratios. The machine is shared: only the ratios, measured side by side, mean much.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BASELINE = "2655408"  # main before issue 11


def measure(problem: str, dt: float, solvers: list[str], time_limit_s: float) -> dict:
    """Run inside the measured tree: only APIs that exist before and after issue 11."""
    import resource
    import statistics
    import time
    import timeit

    import numpy as np

    from aros_bench.judge.solve import solve_one
    from aros_bench.models.catalog import resolve_instance, resolve_scene
    from aros_bench.models.pyomo_model import build_model
    from aros_bench.nlp.prepared import Prepared

    scene, part = resolve_scene(problem, None, None)
    instance = resolve_instance(scene, part, dt)
    began = time.process_time()
    model = build_model(instance)
    built = time.process_time()
    try:  # after issue 11
        from aros_bench.nlp.engine import compile_instance

        nlp = compile_instance(model)
    except ImportError:  # before: the flat SX path, its derivative functions generated up front
        from aros_bench.nlp.compiled import compile_model

        nlp = compile_model(model.model, instance.name)
        nlp.build_functions()
    done = time.process_time()
    prepared = Prepared(instance, model, nlp, done - began)
    out: dict = {
        "engine": getattr(nlp, "engine", "sx"),
        "build_s": prepared.build_s,
        "after_pyomo_s": done - built,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }
    x = nlp.x0 + 0.05
    lam = np.linspace(-1.0, 1.0, nlp.m)
    lean = hasattr(nlp, "jac_values")
    calls = {
        "g": lambda: nlp.g(x),
        "jac": (lambda: nlp.jac_values(x)) if lean else (lambda: nlp.jac(x).data),
        "hess": (lambda: nlp.hess_values(x, 1.0, lam)) if lean else (lambda: nlp.hess(x, 1.0, lam).data),
    }
    for key, call in calls.items():
        out[f"{key}_us"] = 1e6 * statistics.median(timeit.repeat(call, number=20, repeat=7)) / 20
    with tempfile.TemporaryDirectory() as logs:
        for solver in solvers:
            record = solve_one(prepared, solver, None, time_limit_s, "bench", log_dir=Path(logs))
            out[solver] = {
                "status": record.status,
                "cpu_s": record.cpu_s,
                "iterations": record.iterations,
                "setup_s": None if record.build_s is None else record.build_s - prepared.build_s,
            }
    return out


def checkout(baseline: str, into: Path) -> Path:
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", baseline], capture_output=True, check=True)
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(into, filter="data")
    return into


def run_measure(tree: Path, problem: str, dt: float, solvers: list[str], limit: float) -> dict:
    command = [sys.executable, __file__, "--measure", problem, str(dt), str(limit), *solvers]
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    done = subprocess.run(command, capture_output=True, text=True, env=env, cwd=tree)
    if done.returncode != 0:
        return {"error": (done.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(done.stdout.strip().splitlines()[-1])


def ratio(new: float | None, old: float | None) -> str:
    return f"{new / old:6.2f}" if new is not None and old else "     -"


def show(label: str, old: float | None, new: float | None, unit: str) -> None:
    def fmt(v: float | None) -> str:
        return f"{v:10.3f}" if v is not None else "         -"

    print(f"  {label:34} {fmt(old)} {fmt(new)} {ratio(new, old)}  {unit}", flush=True)


def report(problem: str, dt: float, old: dict, new: dict, solvers: list[str]) -> None:
    print(f"\n{problem} Δ={dt:g}   engine {old.get('engine')} → {new.get('engine')}", flush=True)
    print(f"  {'':34} {'old':>10} {'new':>10} {'new/old':>6}")
    for side in (old, new):
        if "error" in side:
            print(f"  error: {side['error']}")
    if "error" in old or "error" in new:
        return
    show("build_s (prepare)", old["build_s"], new["build_s"], "s CPU")
    show("  after the Pyomo build", old["after_pyomo_s"], new["after_pyomo_s"], "s CPU")
    show("peak RSS", old["peak_rss_mb"], new["peak_rss_mb"], "MB")
    for key in ("g", "jac", "hess"):
        show(f"{key} per call", old[f"{key}_us"], new[f"{key}_us"], "µs")
    for solver in solvers:
        a, b = old[solver], new[solver]
        show(f"{solver} setup", a["setup_s"], b["setup_s"], "s CPU")
        show(f"{solver} solve", a["cpu_s"], b["cpu_s"], f"s CPU  {a['status']} → {b['status']}")
        per = [s["cpu_s"] / s["iterations"] * 1e3 if s["cpu_s"] and s["iterations"] else None for s in (a, b)]
        show(f"{solver} per iteration", *per, f"ms  ({a['iterations']} → {b['iterations']} iterations)")


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--measure":
        problem, dt, limit, *solvers = sys.argv[2:]
        print(json.dumps(measure(problem, float(dt), solvers, float(limit))))
        return
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="the old tree's git revision")
    parser.add_argument("--problem", action="append", default=None, help="default: P1b and P4b")
    parser.add_argument("--dts", type=float, nargs="+", default=[0.1, 0.025, 0.005])
    parser.add_argument("--solver", action="append", default=None, help="default: ipopt, uno-filtersqp")
    parser.add_argument("--time-limit", type=float, default=60.0)
    args = parser.parse_args()
    solvers = args.solver or ["ipopt", "uno-filtersqp"]
    with tempfile.TemporaryDirectory(prefix="aros-old-") as folder:
        old_tree = checkout(args.baseline, Path(folder))
        for problem in args.problem or ["P1b", "P4b"]:
            for dt in args.dts:
                old = run_measure(old_tree, problem, dt, solvers, args.time_limit)
                new = run_measure(ROOT, problem, dt, solvers, args.time_limit)
                report(problem, dt, old, new, solvers)


if __name__ == "__main__":
    main()
