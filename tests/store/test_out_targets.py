"""--out never replaces what it should not (issue 22, item 15): our writes are atomic renames, so a
device node, a FIFO, a symlink or another run's records at the path would be swapped for a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.runs import copy_run


@pytest.fixture(scope="module")
def runs(tmp_path_factory, p1a_run) -> tuple[Path, Path]:
    """Two small runs (copies of the session's P1a run): the one a command reads and another one
    beside it."""
    folder = tmp_path_factory.mktemp("runs")
    return copy_run(p1a_run, folder, "mine"), copy_run(p1a_run, folder, "other")


def _targets(tmp_path: Path, other: Path) -> dict[str, Path]:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "real.csv").write_text("keep me\n")
    (tmp_path / "link.csv").symlink_to(tmp_path / "real.csv")
    (tmp_path / "existing.csv").write_text("keep me\n")
    return {
        "fifo": fifo,
        "symlink": tmp_path / "link.csv",
        "other run's records.jsonl": other / "records.jsonl",
        "other run's records.csv": other / "records.csv",
        "existing file": tmp_path / "existing.csv",
        "folder": tmp_path,
    }


SAYS = {
    "fifo": "not a regular file",
    "symlink": "symbolic link",
    "other run's records.jsonl": "never written over",
    "other run's records.csv": "belongs to the run",
    "existing file": "add --force",
    "folder": "is a directory",
}


@pytest.mark.parametrize("command", ["records", "report", "export"])
@pytest.mark.parametrize("what", list(SAYS))
def test_a_target_that_must_not_be_replaced_is_refused_in_one_line(runs, tmp_path, command, what):
    mine, other = runs
    target = _targets(tmp_path, other)[what]
    before = {p: p.read_bytes() for p in (other / "records.jsonl", other / "records.csv")}
    args = {
        "records": ["records", mine, "--out", target],
        "report": ["report", mine, "--out", target],
        "export": ["export", "--problem", "P1a", "--format", "nl", "--out", target],
    }[command]
    assert_one_line_exit_2(aros(*args), SAYS[what])
    assert {p: p.read_bytes() for p in before} == before
    assert (tmp_path / "real.csv").read_text() == "keep me\n"
    assert os.path.islink(tmp_path / "link.csv") and Path(tmp_path / "fifo").is_fifo()


def test_force_overwrites_a_regular_file_but_never_a_device(runs, tmp_path):
    mine, _ = runs
    existing = tmp_path / "existing.csv"
    existing.write_text("old\n")
    assert aros("records", mine, "--out", existing, "--force").code == 0
    assert "solver" in existing.read_text().splitlines()[0].split(",")
    assert aros("records", mine, "--out", "/dev/null", "--force").code == 2
    assert Path("/dev/null").is_char_device()


def test_a_commands_own_defaults_are_rewritten_without_force(runs):
    mine, _ = runs
    assert (mine / "records.csv").is_file()
    default = aros("records", mine)  # RUN/records.csv, derived from RUN's records.jsonl
    named = aros("records", mine, "--out", mine / "records.csv")
    assert default.code == 0 and named.code == 0
    assert "1 records written" in default.err + named.err
