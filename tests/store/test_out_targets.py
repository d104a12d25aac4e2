"""--out never replaces what it should not (issue 22, item 15): our writes are atomic renames, so a
device node, a FIFO, a symlink or another run's records at the path would be swapped for a file."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from aros_bench.cli.app import main


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> tuple[Path, Path]:
    """Two small runs: the one a command reads and another one beside it."""
    folder = tmp_path_factory.mktemp("runs")
    config = folder / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    for name in ("mine", "other"):
        assert main(["bench", "--config", str(config), "--out", str(folder / name)]) == 0
    return folder / "mine", folder / "other"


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
def test_a_target_that_must_not_be_replaced_is_refused_in_one_line(runs, tmp_path, capsys, command, what):
    mine, other = runs
    target = _targets(tmp_path, other)[what]
    before = {p: p.read_bytes() for p in (other / "records.jsonl", other / "records.csv")}
    args = {
        "records": ["records", str(mine), "--out", str(target)],
        "report": ["report", str(mine), "--out", str(target)],
        "export": ["export", "--problem", "P1a", "--format", "nl", "--out", str(target)],
    }[command]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1, err
    assert SAYS[what] in err, err
    assert {p: p.read_bytes() for p in before} == before
    assert (tmp_path / "real.csv").read_text() == "keep me\n"
    assert os.path.islink(tmp_path / "link.csv") and Path(tmp_path / "fifo").is_fifo()


def test_force_overwrites_a_regular_file_but_never_a_device(runs, tmp_path, capsys):
    mine, _ = runs
    existing = tmp_path / "existing.csv"
    existing.write_text("old\n")
    assert main(["records", str(mine), "--out", str(existing), "--force"]) == 0
    assert "solver" in existing.read_text().splitlines()[0].split(",")
    assert main(["records", str(mine), "--out", "/dev/null", "--force"]) == 2
    assert Path("/dev/null").is_char_device()


def test_a_commands_own_defaults_are_rewritten_without_force(runs, capsys):
    mine, _ = runs
    assert (mine / "records.csv").is_file()
    assert main(["records", str(mine)]) == 0  # RUN/records.csv, derived from RUN's records.jsonl
    assert main(["records", str(mine), "--out", str(mine / "records.csv")]) == 0
    assert "1 records written" in capsys.readouterr().err
