"""Run folders a test makes or changes."""

import shutil
from pathlib import Path


def copy_run(run: Path, tmp_path: Path, name: str = "run") -> Path:
    """A copy of a run (a shared one of conftest.py, say) that the test may change."""
    return Path(shutil.copytree(run, tmp_path / name))
