"""Another commit's package beside this checkout, for benchmarks that compare before and after in
one run: `git archive` of that commit into a folder, and `python ARGS` run in a tree, its CPU
measured."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def checkout(commit: str, into: Path) -> Path:
    """The tree of `commit` (package, problems, configs, results) unpacked into `into`."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True)
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(into, filter="data")
    return into


def python_cpu_s(arguments: list[str], tree: Path | None) -> float:
    """User + system CPU of one `python ARGS` process (its children included, from wait4), output
    discarded, one BLAS/OpenMP thread. With a tree, run in it with it on PYTHONPATH: `python -m`
    puts the working folder first on sys.path, so the package imported is that tree's."""
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    if tree is not None:
        env["PYTHONPATH"] = str(tree)
    process = subprocess.Popen(
        [sys.executable, *arguments], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, cwd=tree
    )
    _, status, usage = os.wait4(process.pid, 0)
    process.returncode = os.waitstatus_to_exitcode(status)
    error = process.stderr.read().decode() if process.stderr else ""
    if process.returncode != 0:
        raise SystemExit(f"python {' '.join(arguments)} failed ({process.returncode}): {error[-400:]}")
    return usage.ru_utime + usage.ru_stime
