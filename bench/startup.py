"""The command line's start-up before and after issue 24 item 1, side by side in one run.

    .venv/bin/python bench/startup.py [--baseline 2ce1d2f] [--repeats 5]

The old tree is the package at --baseline, checked out with `git archive` into a temporary folder
and put first on PYTHONPATH; the new tree is this checkout. Each command runs in a fresh process,
old then new then `python -c pass`, repeated; the process's CPU (user + system, from wait4) is the
median over the repeats. Every command reads the same files (this checkout's results/paper). It
prints, per command, old and new CPU seconds, new/old, new over `python -c pass`, and the target.
The machine is shared: the ratios, measured side by side, carry; the seconds move with the load.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
from pathlib import Path

from trees import checkout, python_cpu_s  # bench/trees.py (this script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_BASELINE = "2ce1d2f"  # main when issue 24 measured the start-up
PAPER = str(ROOT / "results" / "paper")
# (label, arguments after `python`, target CPU s or None)
COMMANDS: list[tuple[str, list[str], float | None]] = [
    ("--help", ["-m", "aros_bench", "--help"], 0.3),
    ("list problems", ["-m", "aros_bench", "list", "problems"], 1.0),
    ("table results/paper", ["-m", "aros_bench", "table", PAPER], 1.0),
    ("import aros_bench.cli.app", ["-c", "import aros_bench.cli.app"], None),
]
BARE = ["-c", "pass"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="the old tree's git revision")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"{os.cpu_count()} cores, load average {load}; median of {args.repeats} processes each")
    with tempfile.TemporaryDirectory(prefix="aros-old-") as folder:
        old_tree = checkout(args.baseline, Path(folder))
        times: dict[str, list[float]] = {}
        for _ in range(args.repeats):  # interleaved, so that a change of load hits old and new alike
            times.setdefault("bare", []).append(python_cpu_s(BARE, None))
            for label, arguments, _target in COMMANDS:
                times.setdefault(f"old {label}", []).append(python_cpu_s(arguments, old_tree))
                times.setdefault(f"new {label}", []).append(python_cpu_s(arguments, ROOT))
    bare = statistics.median(times["bare"])
    print(f"\n  {'CPU s':26} {'old':>7} {'new':>7} {'new/old':>7} {'new/bare':>8} {'target':>7}")
    print(f"  {'python -c pass':26} {'':>7} {bare:7.3f}")
    for label, _arguments, target in COMMANDS:
        old, new = statistics.median(times[f"old {label}"]), statistics.median(times[f"new {label}"])
        goal = f"≤ {target:g}" if target is not None else ""
        met = ("met" if new <= target else "MISSED") if target is not None else ""
        print(f"  {label:26} {old:7.3f} {new:7.3f} {new / old:7.2f} {new / bare:8.1f} {goal:>7} {met}")


if __name__ == "__main__":
    main()
