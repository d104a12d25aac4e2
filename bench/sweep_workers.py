"""What a sweep costs beyond its solves, before and after, side by side in one run.

    .venv/bin/python bench/sweep_workers.py [--baseline 1443589] [--repeats 2] [--config configs/ci.toml]

Each tree (the package at --baseline, checked out with `git archive`, and this checkout) runs
`aros-bench bench --config CONFIG -j 1` in a fresh process, old then new, repeated. Per run: the CPU
of that process and of every worker it forked (user + system, from wait4), the solvers' own CPU
(the records' `cpu_s`), and what is left: start-up, preparation, forking, each worker's own
loading, the judgement. It prints the least of the repeats per tree, and new/old. Both trees read
this checkout's configuration and problems. The machine is shared: the ratios, measured side by
side, carry; the seconds move with the load.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

from trees import ROOT, checkout, python_cpu_s  # bench/trees.py (this script's folder is on sys.path)

DEFAULT_BASELINE = "1443589"  # main before the workers stopped paying for the parent's imports


def one_sweep(tree: Path, config: Path, out: Path) -> dict[str, float]:
    """One `bench` of `config` at -j 1 run in `tree`: its CPU with its workers' and the sum of its
    records' cpu_s (s)."""
    arguments = ["-m", "aros_bench", "bench", "--config", str(config), "-j", "1", "--out", str(out)]
    total = python_cpu_s(arguments, tree)
    records = [json.loads(line) for line in (out / "records.jsonl").read_text().splitlines()]
    solving = sum(float(r["cpu_s"] or 0.0) for r in records)
    return {"total": total, "solving": solving, "rest": total - solving, "solves": len(records)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "ci.toml")
    args = parser.parse_args()
    config = args.config.resolve()
    with tempfile.TemporaryDirectory() as scratch:
        old_tree = checkout(args.baseline, Path(scratch) / "old")
        runs: dict[str, list[dict[str, float]]] = {"old": [], "new": []}
        for repeat in range(args.repeats):
            for label, tree in (("old", old_tree), ("new", ROOT)):
                runs[label].append(one_sweep(tree, config, Path(scratch) / f"{label}-{repeat}"))
    best = {label: min(found, key=lambda run: run["total"]) for label, found in runs.items()}
    solves = int(best["new"]["solves"])
    print(f"{config.name} at -j 1, {solves} solves; least of {args.repeats} (CPU s)")
    print(f"{'':34s}{args.baseline:>10s}{'this tree':>12s}{'new/old':>9s}")
    for key, words in (
        ("total", "the sweep's process and its workers"),
        ("solving", "the solvers' own (records' cpu_s)"),
        ("rest", "everything else"),
    ):
        old, new = best["old"][key], best["new"][key]
        print(f"{words:34s}{old:10.2f}{new:12.2f}{new / old:9.2f}")
    per_solve = [best[label]["rest"] / solves for label in ("old", "new")]
    print(f"{'everything else per solve':34s}{per_solve[0]:10.3f}{per_solve[1]:12.3f}")


if __name__ == "__main__":
    main()
