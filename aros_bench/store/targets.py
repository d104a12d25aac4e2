"""May a command write to the file a user named with --out? (issue 22, item 15)

Our writes are atomic renames (store/files.py), so whatever sits at the path is replaced: a device
node, a FIFO or a symlink would be swapped for a plain file (as root, `--out /dev/full` replaced the
system's /dev/full), and another run's records would be lost. So a target must be a regular file or
not exist yet; a symlink is refused, not written through; no run's records.jsonl is ever a target,
nor the records.csv or records.parquet of a run folder other than the command's own; and an
existing file is overwritten only with --force, except the command's own default outputs (the
records.csv or report.md it regenerates inside its run folder).
"""

from __future__ import annotations

import os
import stat
from collections.abc import Iterable
from pathlib import Path

from ..errors import UserError
from .records import RECORDS_JSONL

RUN_TABLES = ("records.csv", "records.parquet")  # derived from a run folder's records.jsonl


def check_target(
    path: Path, *, force: bool, own_defaults: Iterable[Path] = (), run_dir: Path | None = None
) -> None:
    """UserError (one line) unless `path` may be written; see the module docstring. `run_dir` is
    the run the command reads (its own tables may be rewritten), `own_defaults` the files it
    writes when --out is not given."""
    path = Path(path)
    try:
        found = os.lstat(path)
    except FileNotFoundError:
        found = None
    if found is not None and stat.S_ISLNK(found.st_mode):
        raise UserError(f"--out {path} is a symbolic link; give the file itself or a new name")
    if found is not None and stat.S_ISDIR(found.st_mode):
        raise UserError(f"--out {path} is a directory; give a file name")
    if found is not None and not stat.S_ISREG(found.st_mode):
        raise UserError(f"--out {path} is not a regular file (a device, FIFO or socket); give a file name")
    if path.name == RECORDS_JSONL:
        raise UserError(f"--out {path}: a run's {RECORDS_JSONL} is never written over; give another name")
    folder = path.parent.resolve()
    own_run = run_dir is not None and folder == Path(run_dir).resolve()
    if path.name in RUN_TABLES and (folder / RECORDS_JSONL).is_file() and not own_run:
        raise UserError(f"--out {path} belongs to the run in {path.parent}; give a file outside it")
    if found is None or force:
        return
    if any(path.resolve() == Path(default).resolve() for default in own_defaults):
        return
    raise UserError(f"--out {path} exists; add --force to overwrite it")
