"""A run folder's files (store/files.py): one writer per run folder (issue 22, item 17) — a second
bench, --resume or --force on a folder another aros-bench is writing gets one line and exit 2 and
touches none of its records — and files are written with the usual mode."""

from __future__ import annotations

import select
import subprocess
import sys
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.store.files import LOCK_FILE, hold_folder_lock

WAIT_S = 300.0  # a loaded machine takes seconds to import the package; a passing test never waits so long
CONFIG = 'problems = ["P1a"]\nsolvers = ["ipopt"]\n'


@pytest.fixture
def held(tmp_path) -> Path:
    """A run folder whose lock another process holds (a child that locks it and waits)."""
    folder = tmp_path / "run"
    folder.mkdir()
    (folder / "records.jsonl").write_text('{"kept": true}\n')
    code = (
        "import sys, time; from aros_bench.store.files import hold_folder_lock; "
        f"hold_folder_lock({str(folder)!r}); print('locked', flush=True); time.sleep(600)"
    )
    holder = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        ready, _, _ = select.select([holder.stdout], [], [], WAIT_S)  # the event, within a deadline
        line = holder.stdout.readline() if ready else f"nothing within {WAIT_S:g} s"
        assert line.strip() == "locked", f"the holder never said it held the lock (got {line!r})"
        yield folder
    finally:
        holder.kill()
        holder.wait(timeout=60)


@pytest.mark.parametrize("extra", [[], ["--resume"], ["--force"]], ids=["bench", "--resume", "--force"])
def test_a_second_writer_is_refused_in_one_line(held, tmp_path, extra):
    """The second writer runs in this process: the lock it meets is the holder's, another process's."""
    config = tmp_path / "c.toml"
    config.write_text(CONFIG)
    refused = aros("bench", "--config", config, "--out", held, *extra)
    assert_one_line_exit_2(refused, "being written by another aros-bench")
    assert (held / "records.jsonl").read_text() == '{"kept": true}\n'


def test_the_lock_goes_with_its_process(tmp_path):
    folder = tmp_path / "run"
    code = f"from aros_bench.store.files import hold_folder_lock; hold_folder_lock({str(folder)!r})"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=300)
    hold_folder_lock(folder)  # the first process has ended: free (LOCK_NB would raise otherwise)
    assert (folder / LOCK_FILE).is_file()
    hold_folder_lock(folder)  # this process again: still its own


def test_files_are_written_with_the_usual_mode(p1a_run, tmp_path):
    import os

    mask = os.umask(0)
    os.umask(mask)
    expected = 0o666 & ~mask
    for name in ("records.jsonl", "records.csv"):
        assert (p1a_run / name).stat().st_mode & 0o777 == expected, name
    assert aros("report", p1a_run, "--out", tmp_path / "r.md").code == 0
    for name in ("r.md", "r.html"):
        assert (tmp_path / name).stat().st_mode & 0o777 == expected, name
