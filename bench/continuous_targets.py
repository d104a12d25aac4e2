"""The continuous-time method's targets, before and after, side by side in one run.

    .venv/bin/python bench/continuous_targets.py [--baseline 2ce1d2f] [--repeats 3] [--solvers …]

Both trees — the package at --baseline (checked out with `git archive`) and this checkout — run
bench/continuous_child.py in a child process each, one after the other on the same machine: per Pb
and solver, the adaptive exchange method from Δ = 0.1 (start 0) and the fixed Δ = 0.025 solve, the
least of `--repeats` each. It prints, per problem and solver, before and after: planning CPU
(`plan_s`: the solves plus the method's own scans — and, in trees before the loop stopped on a clean
scan, its certificates — never the judgement), rounds, rows, objective; after/before; and the
targets:

- plan_s ≤ the same solver's fixed Δ = 0.025 cpu_s (every solver that certifies);
- objective ≤ 1.005 × the same solver's fixed Δ = 0.005 objective, from the committed run
  results/continuous (the objective of a solve does not depend on the machine; the ten comparable
  cells are ipopt, uno-filtersqp, nlopt-slsqp on P1b–P4b without nlopt-slsqp's P3b/P4b);
- per problem, the fastest certified plan_s ≤ 0.1 s (aim 0.03 s on P1b–P2b).

The machine is shared: ratios measured side by side carry, seconds move with the load.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

from trees import ROOT, checkout  # bench/trees.py (this script's folder is on sys.path)

from aros_bench.judge.record_view import views
from aros_bench.store.reading import read_run_records

DEFAULT_BASELINE = "2ce1d2f"  # main when issue 24 measured the method
PROBLEMS = ("P1b", "P2b", "P3b", "P4b")
CERTIFYING = (
    "ipopt",
    "ipopt-lbfgs",
    "cyipopt",
    "snopt",
    "bonmin",
    "uno-filtersqp",
    "nlopt-slsqp",
    "scipy-slsqp",
)
QUALITY_SOLVERS = ("ipopt", "uno-filtersqp", "nlopt-slsqp")
QUALITY_LEFT_OUT = {("nlopt-slsqp", "P3b"), ("nlopt-slsqp", "P4b")}  # their Δ = 0.005 solves fail
AIM_S, AIM_FAST_S = 0.1, 0.03
OBJECTIVE_RATIO = 1.005


def measured(tree: Path, repeats: int, solvers: list[str]) -> dict[tuple[str, str], dict]:
    env = {**os.environ, "PYTHONPATH": str(tree), "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    child = ROOT / "bench" / "continuous_child.py"
    arguments = [sys.executable, str(child), str(repeats), ",".join(PROBLEMS), ",".join(solvers)]
    done = subprocess.run(arguments, capture_output=True, text=True, env=env, cwd=tree)
    if done.returncode != 0:
        raise SystemExit(f"{tree}: the child failed ({done.returncode}): {done.stderr[-600:]}")
    found = {}
    for line in done.stdout.splitlines():
        row = json.loads(line)
        if "unavailable" in row:
            print(
                f"{tree.name}: {row['solver']} is not available here ({row['unavailable']})", file=sys.stderr
            )
            continue
        found[(row["problem"], row["solver"])] = row
    return found


def fine_objectives() -> dict[tuple[str, str], float]:
    """The fixed Δ = 0.005 objective of each (problem, solver) that solved it, from results/continuous
    (read as every table reads records: store's reader, the judge's RecordView)."""
    found = {}
    for view in views(read_run_records(ROOT / "results" / "continuous")):
        fine = view.part == "b" and view.fixed and view.dt is not None and math.isclose(view.dt, 5e-3)
        if fine and view.start == 0 and view.status == "optimal" and view.verifiable_objective is not None:
            found[(view.problem, view.solver)] = view.verifiable_objective
    return found


def _number(value: float | None, digits: int = 3) -> str:
    return "—" if value is None else f"{value:.{digits}f}"


def _ratio(top: float | None, bottom: float | None) -> float | None:
    return None if top is None or bottom is None or bottom <= 0 else top / bottom


def report(before: dict, after: dict, fine: dict) -> None:
    print(
        f"{'problem':7} {'solver':14} | {'before: plan_s':>14} {'rounds':>6} {'rows':>5} {'objective':>9} |"
        f" {'after: plan_s':>13} {'rounds':>6} {'rows':>5} {'objective':>9} {'cert':>5} |"
        f" {'after/before':>12} {'plan/f025 ≤ 1':>13} {'f/f005 ≤ 1.005':>14}"
    )
    quality_met = quality_cells = plan_met = plan_cells = 0
    before_quality = before_plan = before_plan_cells = 0
    for problem in PROBLEMS:
        for solver in CERTIFYING:
            old, new = before.get((problem, solver)), after.get((problem, solver))
            if new is None:
                continue
            old = old or {}
            if old.get("certified"):
                before_plan_cells += 1
                old_plan = _ratio(old.get("plan_s"), old.get("fixed_025_cpu_s"))
                before_plan += old_plan is not None and old_plan <= 1.0
                if solver in QUALITY_SOLVERS and (solver, problem) not in QUALITY_LEFT_OUT:
                    old_quality = _ratio(old.get("objective"), fine.get((problem, solver)))
                    before_quality += old_quality is not None and old_quality <= OBJECTIVE_RATIO
            certified = bool(new["certified"])
            plan_ratio = _ratio(new["plan_s"], new["fixed_025_cpu_s"]) if certified else None
            if certified:
                plan_cells += 1
                plan_met += plan_ratio is not None and plan_ratio <= 1.0
            objective_ratio = _ratio(new["objective"], fine.get((problem, solver))) if certified else None
            if solver in QUALITY_SOLVERS and (solver, problem) not in QUALITY_LEFT_OUT:
                quality_cells += 1
                quality_met += objective_ratio is not None and objective_ratio <= OBJECTIVE_RATIO
            print(
                f"{problem:7} {solver:14} | {_number(old.get('plan_s')):>14} {old.get('rounds') or '—':>6}"
                f" {old.get('rows_final') or '—':>5} {_number(old.get('objective'), 5):>9} |"
                f" {_number(new['plan_s']):>13} {new['rounds'] or '—':>6} {new['rows_final'] or '—':>5}"
                f" {_number(new['objective'], 5):>9} {'yes' if certified else 'no':>5} |"
                f" {_number(_ratio(new['plan_s'], old.get('plan_s')), 2):>12}"
                f" {_number(plan_ratio, 2):>13} {_number(objective_ratio, 4):>14}"
            )
    print()
    print(
        f"plan_s ≤ the solver's fixed Δ = 0.025 cpu_s: after {plan_met} of {plan_cells} certified cells"
        f" (before {before_plan} of {before_plan_cells}, against its own tree's fixed solve)"
    )
    print(
        f"objective ≤ {OBJECTIVE_RATIO} × fixed Δ = 0.005: after {quality_met} of {quality_cells} cells"
        f" (before {before_quality}; target ≥ 9)"
    )
    for label, rows in (("before", before), ("after", after)):
        certified = [r for r in rows.values() if r["certified"]]
        print(
            f"{label}: rounds {sum(r['rounds'] or 0 for r in certified)},"
            f" rows {sum(r['rows_final'] or 0 for r in certified)} over {len(certified)} certified cells"
        )
    print()
    print(f"{'problem':7} {'fastest certified plan_s: before':>32} {'after':>24}  target")
    for problem in PROBLEMS:
        cells = []
        for rows in (before, after):
            best = min(
                (
                    r
                    for (p, _), r in rows.items()
                    if p == problem and r["certified"] and r["plan_s"] is not None
                ),
                key=lambda r: r["plan_s"],
                default=None,
            )
            cells.append("none certified" if best is None else f"{best['plan_s']:.3f} s {best['solver']}")
        aim = f"≤ {AIM_S:g} s" + (f" (aim {AIM_FAST_S:g} s)" if problem in ("P1b", "P2b") else "")
        print(f"{problem:7} {cells[0]:>32} {cells[1]:>24}  {aim}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--solvers", default=",".join(CERTIFYING))
    args = parser.parse_args()
    solvers = args.solvers.split(",")
    with tempfile.TemporaryDirectory() as folder:
        old_tree = checkout(args.baseline, Path(folder))
        print(f"before: {args.baseline} ({old_tree}); after: this checkout ({ROOT})", flush=True)
        before = measured(old_tree, args.repeats, solvers)
        after = measured(ROOT, args.repeats, solvers)
    report(before, after, fine_objectives())


if __name__ == "__main__":
    main()
