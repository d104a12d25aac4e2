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


def packaged_or_given(path: Path) -> Path:
    """`path` if it exists; else, for configs/NAME and results/baseline.csv, the copy shipped with the
    package, so that `aros-bench regress` and `bench --config configs/paper.toml` work outside a
    checkout. Anything else is returned as given (and reported missing by its reader)."""
    path = Path(path)
    if path.exists() or len(path.parts) != 2 or path.parts[0] not in ("configs", "results"):
        return path
    package = Path(__file__).parent
    # installed: package data beside the modules; editable: the checkout the package lives in
    for shipped in (package / path, package.parent / path):
        if shipped.is_file():
            return shipped
    return path
