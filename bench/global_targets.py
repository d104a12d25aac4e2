"""Issue 25's targets for the global rows, from a run of configs/global.toml (and, optionally, of
configs/global-suite.toml):

    .venv/bin/python bench/global_targets.py [RUN] [--suite RUN]

Per paper Pa, from `table --table global`'s model (report/global_table.py): the best verified
objective, the best bound no verified point contradicts, the gap, and each global row's CPU
seconds until its bound was within 1e−2, 1e−3 and 1e−4 of the best verified objective. The
targets:

- every paper Pa proven within 1e−4 by some row;
- time to 1e−4 ≤ 60 s per paper Pa (aim 30 s), the fastest row's;
- scip-global, the open-source row, within 1e−3 at its limit (300 s in configs/global.toml).

With --suite: how many suite Pa are proven within 1e−4, and for how many the best known
objective (the scene's reference posture, the best of 16 IPOPT starts) is within 1e−4 of the
bound, i.e. is the global optimum. Times are CPU seconds; they move with the machine's load,
the proofs do not.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from aros_bench.judge.record_view import views
from aros_bench.report.global_table import GAP_TARGETS, GLOBAL, PROVEN_GAP
from aros_bench.store.reading import read_run_records

PAPER = ("P1a", "P2a", "P3a", "P4a")
LIMIT_S, AIM_S = 60.0, 30.0
SCIP_GAP = 1e-3


def seconds(value: object) -> float | None:
    return None if value is None or (isinstance(value, float) and math.isnan(value)) else float(value)


def text(value: float | None, pattern: str = "{:.1f}") -> str:
    return "—" if value is None else pattern.format(value)


def paper(run: Path) -> list[str]:
    model = GLOBAL.build(views(read_run_records(run)), "first")
    frame = model.frame.set_index("problem")
    lines = [
        "problem  best objective  best bound  gap      proven  "
        + "  ".join(f"{s} s to 1e-2/1e-3/1e-4" for s in model.solvers)
    ]
    verdicts: dict[str, list[bool]] = {"proven": [], "fast": [], "aim": [], "scip": []}
    for problem in PAPER:
        if problem not in frame.index:
            lines.append(f"{problem}  no records")
            for verdict in verdicts.values():
                verdict.append(False)
            continue
        row = frame.loc[problem]
        times = {s: [seconds(row.get(f"{s}_s_to_{t:g}")) for t in GAP_TARGETS] for s in model.solvers}
        fastest = min((t[-1] for t in times.values() if t[-1] is not None), default=None)
        gap = seconds(row["gap"])
        scip_gap = times.get("scip-global", [None] * 3)[1]
        verdicts["proven"].append(bool(row["proven"]))
        verdicts["fast"].append(fastest is not None and fastest <= LIMIT_S)
        verdicts["aim"].append(fastest is not None and fastest <= AIM_S)
        verdicts["scip"].append(scip_gap is not None)
        shown = "  ".join(" / ".join(text(t) for t in ts) for ts in times.values())
        lines.append(
            f"{problem}      {row['objective']:.7f}       {text(seconds(row['bound']), '{:.7f}')}  "
            f"{text(gap, '{:.1e}')}  {'yes' if row['proven'] else 'no ':3}     {shown}"
        )
    lines += [
        "",
        f"every paper Pa proven within {PROVEN_GAP:g}: {sum(verdicts['proven'])}/4"
        f" ({'met' if all(verdicts['proven']) else 'missed'})",
        f"time to {PROVEN_GAP:g} ≤ {LIMIT_S:g} s (fastest row): {sum(verdicts['fast'])}/4"
        f" ({'met' if all(verdicts['fast']) else 'missed'}); ≤ {AIM_S:g} s: {sum(verdicts['aim'])}/4",
        f"scip-global within {SCIP_GAP:g} at its limit: {sum(verdicts['scip'])}/4"
        f" ({'met' if all(verdicts['scip']) else 'missed'})",
    ]
    return lines


def suite(run: Path) -> list[str]:
    from aros_bench.problem.scene import load_scene, scene_file_path

    records = views(read_run_records(run))
    model = GLOBAL.build(records, "first")
    frame = model.frame
    proven = int(frame["proven"].sum())
    files = {r.problem: r.scene_file for r in records}
    global_known = 0
    for _, row in frame.iterrows():
        scene = load_scene(scene_file_path(files[row["problem"]]))
        reference, bound = scene.reference, seconds(row["bound"])
        if reference is None or bound is None or not row["proven"]:
            continue
        home = scene.robot.theta_home_rad
        best_known = float(((home - reference.theta_f_rad) ** 2).sum())
        global_known += (best_known - bound) / abs(best_known) <= PROVEN_GAP
    return [
        f"suite Pa proven within {PROVEN_GAP:g}: {proven}/{len(frame)}",
        f"suite Pa whose best known objective (16 IPOPT starts) is the global optimum within {PROVEN_GAP:g}:"
        f" {global_known}/{proven} of the proven",
    ]


def verdicts(run: Path, optima: Path) -> list[str]:
    """Each Pa cell of a robustness run (start 0, Tables 1–2's verdict) against the proven global
    optimum: does an optimal verdict find it, and are the coin-flips the ones that miss it?"""
    from aros_bench.report.paper_tables import coin_flip_cells

    proven = GLOBAL.build(views(read_run_records(optima)), "first").frame
    optimum = {r["problem"]: float(r["objective"]) for _, r in proven.iterrows() if r["proven"]}
    records = views(read_run_records(run))
    flips = coin_flip_cells(records)
    rows = ["cell                       start-0 verdict            objective  global?  coin-flip?"]
    counts = {(g, f): 0 for g in (True, False) for f in (True, False)}
    for r in records:
        if r.part != "a" or r.start != 0 or r.repeat != 0 or not r.unperturbed or r.problem not in optimum:
            continue
        best = optimum[r.problem]
        found = r.solved and r.objective is not None and (r.objective - best) / abs(best) <= PROVEN_GAP
        flip = (r.solver, r.problem, None) in flips
        counts[(found, flip)] += 1
        objective = text(r.objective, "{:.6f}")
        marks = f"{'yes' if found else 'no':7}  {'yes' if flip else 'no'}"
        rows.append(f"{r.problem} {r.solver:22} {r.status:19} {objective:>10}  {marks}")
    rows += [
        "",
        f"global optimum at start 0: {counts[(True, False)]} stable + {counts[(True, True)]} coin-flips;"
        f" missed: {counts[(False, False)]} stable + {counts[(False, True)]} coin-flips",
    ]
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", nargs="?", default="results/global", type=Path)
    parser.add_argument("--suite", type=Path, default=None)
    parser.add_argument("--verdicts", type=Path, default=None, help="a run with perturbed copies")
    arguments = parser.parse_args()
    print("\n".join(paper(arguments.run)))
    if arguments.verdicts is not None:
        print()
        print("\n".join(verdicts(arguments.verdicts, arguments.run)))
    if arguments.suite is not None:
        print()
        print("\n".join(suite(arguments.suite)))


if __name__ == "__main__":
    main()
