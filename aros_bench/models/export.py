"""Export a model for AMPL-protocol solvers and NEOS: AMPL .nl (+ .row/.col) or GAMS .gms."""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import pyomo.environ as pyo

from ..errors import UserError
from .pyomo_model import deep_recursion

FORMATS = ("nl", "gms")
PYOMO_WRITER = {"nl": "nl", "gms": "gams"}  # our format names (file suffixes) → Pyomo's writer names
# .nl files exactly as the model is (the full model as docs/model.md counts it: no presolve by the
# writer, constant rows kept); the reduced problem of nlp/compiled.py is written with these too
NL_OPTIONS = {"symbolic_solver_labels": True, "linear_presolve": False, "skip_trivial_constraints": False}


def default_export_name(problem: str, dt: float | None, fmt: str) -> str:
    suffix = f"_dt{dt:g}" if dt is not None else ""
    return f"{problem}{suffix}.{fmt}"


def write_model(
    model: pyo.ConcreteModel, path: Path, fmt: str, check: Callable[[Path], None] = lambda path: None
) -> list[Path]:
    """Write into a scratch folder beside the target, then move into place (nothing half written);
    `check` may refuse any of the files to be replaced (.nl, .row, .col) before one is moved."""
    if fmt not in FORMATS:
        raise UserError(f"unknown export format {fmt!r}: use nl or gms")
    path = Path(path)
    if path.is_dir():
        raise UserError(f"--out {path} is a directory; give a file name")
    if not path.parent.exists():
        raise UserError(f"--out {path}: folder {path.parent} does not exist")
    scratch = Path(tempfile.mkdtemp(dir=path.parent, prefix=".export-"))
    try:
        staged = scratch / path.name
        options = NL_OPTIONS if fmt == "nl" else {"symbolic_solver_labels": True}
        with deep_recursion():
            model.write(str(staged), format=PYOMO_WRITER[fmt], io_options=options)
        produced = sorted(scratch.iterdir())
        for staged_file in produced:
            check(path.parent / staged_file.name)
        for staged_file in produced:
            os.replace(staged_file, path.parent / staged_file.name)
        return [path.parent / staged_file.name for staged_file in produced]
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
