"""A sweep end to end (sweep/runner.py): records, resume without duplicates, crashing and hanging
solvers contained, -j, a run folder never appended to, and bad configs refused in one line."""

import json
import os
import signal
import time
from collections import Counter
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.fake_solvers import FakeSolver

from aros_bench.errors import UserError
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, SolveResult
from aros_bench.store.reading import read_records
from aros_bench.store.records import RECORD_KEYS
from aros_bench.sweep import worker
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep


class Aborts(FakeSolver):
    """Test plugin: takes the whole process down, as a crashing C solver would."""

    name = "test-abort"

    def solve(self, nlp, options, limits):
        os.kill(os.getpid(), signal.SIGABRT)
        return SolveResult(x=None, claim=Claim.CONVERGED, solver_status="unreachable")


class Hangs(Aborts):
    """Test plugin: never returns and ignores the time limit it is given."""

    name = "test-hang"

    def solve(self, nlp, options, limits):
        while True:
            time.sleep(0.05)


@pytest.fixture
def misbehaving():
    registry.register("test-abort", Aborts)
    registry.register("test-hang", Hangs)
    yield
    registry.unregister("test-abort")
    registry.unregister("test-hang")


def write_config(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(text)
    return path


def test_tiny_sweep_end_to_end_and_resume(tmp_path):
    config = load_config(
        write_config(
            tmp_path,
            """
problems = ["P1a", "P3b"]
dts = [0.1]
solvers = ["ipopt", "scipy-slsqp"]
repeats = 2
time_limit_s = 30
""",
        )
    )
    out = tmp_path / "run"
    counts = Sweep(config, out, jobs=2, repeats=None, resume=False).execute()
    records = read_records(out)
    assert len(records) == 2 * 2 * 2
    assert sum(counts.values()) == 8
    assert all(tuple(r) == RECORD_KEYS for r in records)
    assert all(r["jobs"] == 2 for r in records)
    assert {(r["problem"], r["solver"], r["repeat"]) for r in records} == {
        (p, s, k) for p in ("P1a", "P3b") for s in ("ipopt", "scipy-slsqp") for k in (0, 1)
    }
    ipopt_pa = [r for r in records if r["problem"] == "P1a" and r["solver"] == "ipopt"]
    assert all(r["status"] == "optimal" for r in ipopt_pa)
    assert (out / "records.csv").is_file()
    # a second pass with --resume has nothing left to do and writes nothing twice
    again = Sweep(config, out, jobs=1, repeats=None, resume=True).execute()
    assert sum(again.values()) == 0
    assert len(read_records(out)) == 8


def test_resume_after_a_partial_run_completes_without_duplicates(tmp_path):
    config = load_config(
        write_config(
            tmp_path,
            """
problems = ["P1a", "P2a"]
solvers = ["ipopt", "uno-filtersqp"]
""",
        )
    )
    out = tmp_path / "run"
    Sweep(config, out, jobs=1, repeats=None, resume=False).execute()
    lines = (out / "records.jsonl").read_text().splitlines()
    # as if killed after two records, one of them cut short mid-line
    (out / "records.jsonl").write_text("\n".join(lines[:2]) + "\n" + lines[2][: len(lines[2]) // 2])
    Sweep(config, out, jobs=1, repeats=None, resume=True).execute()
    records = read_records(out)
    keys = Counter((r["problem"], r["solver"]) for r in records)
    assert len(records) == 4 and set(keys.values()) == {1}


def test_crashing_and_hanging_solvers_are_contained(tmp_path, misbehaving, monkeypatch):
    # the hung child is killed at 4 × its 1 s limit + the grace: 2 s of grace, not 10, for a child
    # whose setup is a fork and whose checks never come (the test waited 14 s for nothing)
    monkeypatch.setattr(worker, "KILL_GRACE_S", 2.0)
    config = load_config(
        write_config(
            tmp_path,
            """
problems = ["P1a"]
solvers = ["test-abort", "test-hang", "ipopt"]
time_limit_s = 1
""",
        )
    )
    out = tmp_path / "run"
    began = time.monotonic()
    Sweep(config, out, jobs=2, repeats=None, resume=False).execute()
    assert time.monotonic() - began < 30
    by_solver = {r["solver"]: r for r in read_records(out)}
    assert by_solver["test-abort"]["status"] == "error"
    assert "SIGABRT" in by_solver["test-abort"]["message"]
    assert by_solver["test-hang"]["status"] == "time_limit"
    assert by_solver["ipopt"]["status"] == "optimal"
    assert all(json.dumps(r, allow_nan=False) for r in by_solver.values())


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('problems = ["P9a"]\nsolvers = ["ipopt"]', "problems"),
        ('problems = ["P1b"]\nsolvers = ["ipopt"]', "dts"),
        ('problems = ["P1b"]\ndts = [0.3]\nsolvers = ["ipopt"]', "dts"),
        ('problems = ["P1a"]\nsolvers = ["nosuch"]', "unknown solver"),
        ('problems = ["P1a"]\nsolvers = ["ipopt"]\n[options.ipopt]\nnope = 1', "unknown option"),
        ('problems = ["P1a"]\nsolvers = ["ipopt"]\n[limits.snopt]\ntime_limit_s = 3', "limits"),
        ('problems = ["P1a"]\nsolvers = ["ipopt"]\nrepeat = 2', "repeat: unknown key"),
        ('problems = ["P1a"]\nsolvers = ["ipopt"]\nrepeats = 0', "repeats"),
    ],
    ids=[
        "no-such-problem",
        "pb-without-dts",
        "dt-not-a-divisor",
        "no-such-solver",
        "no-such-option",
        "limits-of-a-solver-not-run",
        "repeat-misspelt",
        "no-repeats",
    ],
)
def test_bad_config_is_one_line_user_error(tmp_path, text, message):
    with pytest.raises(UserError, match=message):
        load_config(write_config(tmp_path, text))


def test_bench_never_appends_a_second_sweep(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    out = tmp_path / "out"
    assert aros("bench", "--config", config, "--out", out).code == 0
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", out), "--resume", "--force")
    assert len(read_records(out)) == 1
    assert aros("bench", "--config", config, "--out", out, "--resume").code == 0
    assert len(read_records(out)) == 1  # nothing left to run
    assert aros("bench", "--config", config, "--out", out, "--force").code == 0
    assert len(read_records(out)) == 1  # started over, not appended
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", out, "--resume", "--force"), "one")


def test_run_and_regress_never_append_to_a_run(tmp_path):
    out = tmp_path / "o"
    assert aros("run", "--problem", "P1a", "--out", out).code == 0
    assert_one_line_exit_2(aros("run", "--problem", "P1a", "--out", out), "already holds records", "--force")
    assert aros("run", "--problem", "P1a", "--out", out, "--force").code == 0
    assert len(read_records(out)) == 1
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    args = ["regress", "--config", str(config), "--out", str(out)]
    assert_one_line_exit_2(aros(*args), "already holds records")


def test_resume_with_other_options_is_refused(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    out = tmp_path / "o"
    assert aros("bench", "--config", config, "--out", out).code == 0
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n[options.ipopt]\nmax_iter = 2\n')
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", out, "--resume"), "other options")
    assert len(read_records(out)) == 1


def test_a_full_disk_says_how_to_go_on(monkeypatch, tmp_path):
    import errno

    import aros_bench.sweep.request as run_module

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(run_module, "execute", full)
    assert_one_line_exit_2(
        aros("run", "--problem", "P1a", "--out", tmp_path / "o"), "No space left", "--resume"
    )


def test_run_takes_jobs(tmp_path):
    out = tmp_path / "out"
    assert (
        aros("run", "--problem", "P1a", "--solver", "ipopt", "--starts", "2", "-j", "2", "--out", out).code
        == 0
    )
    records = read_records(out)
    assert sorted(r["start"] for r in records) == [0, 1] and {r["jobs"] for r in records} == {2}
    assert_one_line_exit_2(aros("run", "--problem", "P1a", "-j", "0", "--out", tmp_path / "o2"), "-j")
