"""How fast this machine is right now: the CPU seconds of a fixed pure-Python loop, to print beside
a figure that is not a ratio (a suite's or a sweep's wall time).

    .venv/bin/python bench/machine_speed.py [--repeats 3]

On the shared 2-core machine these docs were measured on, the same additions run at a module's top
level (a slower loop than this one's, docs/speed.md) moved by a factor of 2.5 within one hour, each
time alone: two figures taken at different speeds are not comparable, while a ratio measured side
by side in one run is.
"""

from __future__ import annotations

import argparse
import statistics
import time

ADDITIONS = 30_000_000


def loop_cpu_s() -> float:
    began = time.process_time()
    total = 0
    for i in range(ADDITIONS):
        total += i
    return time.process_time() - began


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    spent = [loop_cpu_s() for _ in range(args.repeats)]
    print(f"{ADDITIONS:,} additions: {statistics.median(spent):.2f} s of CPU (median of {args.repeats})")


if __name__ == "__main__":
    main()
