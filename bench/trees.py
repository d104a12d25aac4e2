"""Another commit's package beside this checkout, for benchmarks that compare before and after in
one run: `git archive` of that commit into a folder, put first on a child's PYTHONPATH."""

from __future__ import annotations

import io
import subprocess
import tarfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def checkout(commit: str, into: Path) -> Path:
    """The tree of `commit` (package, problems, configs, results) unpacked into `into`."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", commit], capture_output=True, check=True)
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        tar.extractall(into, filter="data")
    return into
