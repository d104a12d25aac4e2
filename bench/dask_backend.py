"""Issue 14's targets, side by side in one run: the Dask backend on a LocalCluster of 2 workers
against the local backend at -j 2.

    .venv/bin/python bench/dask_backend.py [--rounds 2]

1. configs/ci.toml (48 solves) with `bench -j 2` and with `bench --backend dask --scheduler
   local:2`: wall time of the whole command (cluster start and close included) and the ratio
   (target ≤ 1.3).
2. Overhead per task: P1a × scipy-slsqp repeated 16 and 112 times (the same solve each time, about
   30 ms) on each backend. The extra 96 tasks cost ΔT_local and ΔT_dask of wall time;
   (ΔT_dask − ΔT_local) × 2 workers / 96 is the Dask backend's cost per task over the local one,
   start-up excluded (target ≤ 50 ms). The spread over rounds is printed beside it.

Each command runs as a subprocess, `rounds` times, alternating backends; medians are printed. The
machine is shared: compare the ratios, not the seconds. Only 127.0.0.1 is used.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BACKENDS = {"-j 2": ["-j", "2"], "local:2": ["--backend", "dask", "--scheduler", "local:2"]}
FEW, MANY = 16, 112
WORKERS = 2


def _wall(config: Path, backend: list[str], scratch: Path) -> float:
    out = Path(tempfile.mkdtemp(dir=scratch))
    command = [
        sys.executable,
        "-m",
        "aros_bench",
        "bench",
        "--config",
        str(config),
        "--out",
        str(out / "run"),
    ]
    began = time.perf_counter()
    done = subprocess.run([*command, *backend], capture_output=True, text=True)
    took = time.perf_counter() - began
    if done.returncode != 0:
        sys.exit(f"{' '.join(command + backend)} failed:\n{done.stderr[-2000:]}")
    return took


def _repeats_config(scratch: Path, repeats: int) -> Path:
    path = scratch / f"p1a_{repeats}.toml"
    path.write_text(f'problems = ["P1a"]\nsolvers = ["scipy-slsqp"]\nrepeats = {repeats}\n')
    return path


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    scratch = Path(tempfile.mkdtemp(prefix="aros-dask-bench-"))
    configs = {"ci.toml": ROOT / "configs" / "ci.toml"}
    configs |= {f"P1a×{n}": _repeats_config(scratch, n) for n in (FEW, MANY)}
    walls: dict[tuple[str, str], list[float]] = {}
    for _ in range(args.rounds):
        for name, config in configs.items():
            for backend, flags in BACKENDS.items():
                walls.setdefault((name, backend), []).append(_wall(config, flags, scratch))
    median = {key: statistics.median(values) for key, values in walls.items()}
    print(f"median wall time of the whole command over {args.rounds} rounds (s)")
    print(f"{'config':12} {'-j 2':>8} {'local:2':>8} {'ratio':>7}")
    for name in configs:
        local, dask = median[(name, "-j 2")], median[(name, "local:2")]
        print(f"{name:12} {local:8.2f} {dask:8.2f} {dask / local:7.2f}")
    extra = MANY - FEW
    local_slope = median[(f"P1a×{MANY}", "-j 2")] - median[(f"P1a×{FEW}", "-j 2")]
    dask_slope = median[(f"P1a×{MANY}", "local:2")] - median[(f"P1a×{FEW}", "local:2")]
    per_task_ms = (dask_slope - local_slope) * WORKERS / extra * 1000
    rounds = [
        (walls[(f"P1a×{MANY}", "local:2")][i] - walls[(f"P1a×{FEW}", "local:2")][i])
        - (walls[(f"P1a×{MANY}", "-j 2")][i] - walls[(f"P1a×{FEW}", "-j 2")][i])
        for i in range(args.rounds)
    ]
    each = ", ".join(f"{r * WORKERS / extra * 1000:.0f}" for r in rounds)
    ratio = median[("ci.toml", "local:2")] / median[("ci.toml", "-j 2")]
    print(f"ci.toml: local:2 / -j 2 = {ratio:.2f} (target ≤ 1.3)")
    print(
        f"per task, {extra} more tasks: -j 2 {local_slope * WORKERS / extra * 1000:.0f} ms, local:2 "
        f"{dask_slope * WORKERS / extra * 1000:.0f} ms of worker time; Dask's overhead {per_task_ms:.0f} ms "
        f"(target ≤ 50 ms; round by round: {each} ms)"
    )


if __name__ == "__main__":
    main()
