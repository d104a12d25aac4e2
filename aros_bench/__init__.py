"""aros-bench: the ARoS human-like reach-to-grasp optimization benchmark."""

from importlib.resources import files
from pathlib import Path

__version__ = "0.1.0"


def problems_dir() -> Path:
    """The robot and scene files shipped with the package (the repository's problems/)."""
    return Path(str(files("aros_bench.problems")))


def docs_dir() -> Path:
    """The user reference shipped with the package (the repository's docs/)."""
    return Path(str(files("aros_bench.docs")))
