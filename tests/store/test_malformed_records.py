"""Defects a newcomer and a fault campaign found (issue "Hardening"), each pinned by a test."""

import json
import shutil
from pathlib import Path

import pytest
from support.interruptible import Process, finish, process, sigint_default, wait_for
from support.paths import REPO

from aros_bench.cli.app import main
from aros_bench.store.reading import read_records
from aros_bench.store.records import SCHEMA_VERSION


@pytest.fixture(scope="module")
def p1a_run(tmp_path_factory) -> Path:
    """One verified P1a record (ipopt), to be copied and damaged."""
    out = tmp_path_factory.mktemp("p1a") / "run"
    assert main(["run", "--problem", "P1a", "--solver", "ipopt", "--out", str(out)]) == 0
    return out


def damaged(p1a_run: Path, tmp_path: Path, *lines: str) -> Path:
    """A copy of the run whose records.jsonl holds these lines ("GOOD" = the real record)."""
    good = (p1a_run / "records.jsonl").read_text().strip()
    run = tmp_path / "damaged"
    shutil.copytree(p1a_run, run)
    (run / "records.jsonl").write_text("".join((good if line == "GOOD" else line) + "\n" for line in lines))
    return run


def edited(p1a_run: Path, tmp_path: Path, **changes) -> Path:
    record = json.loads((p1a_run / "records.jsonl").read_text())
    record.update(changes)
    return damaged(p1a_run, tmp_path, json.dumps(record))


def one_line_exit_2(capsys, argv: list[str], *words: str) -> str:
    capsys.readouterr()  # what earlier commands printed
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for word in words:
        assert word in err, err
    return err


# 1 -----------------------------------------------------------------------------------------------
def test_ampl_solver_given_by_path_runs_and_logs(tmp_path, capsys):
    exe = tmp_path / "bin dir" / "fake-solver"
    exe.parent.mkdir()
    # an AMPL-protocol solver that hands the start back as its answer: one .sol, solve_result_num 0
    exe.write_text(
        "#!/bin/sh\n[ \"$1\" = problem.nl ] || { echo 'fake 1.0'; exit 0; }\n"
        "n=$(sed -n 2p problem.nl | awk '{print $1}')\n"
        "{ printf 'fake: done\\n\\nOptions\\n3\\n1\\n1\\n0\\n0\\n0\\n%s\\n%s\\n' $n $n\n"
        "  i=0; while [ $i -lt $n ]; do echo 0; i=$((i+1)); done; echo 'objno 0 0'; } > problem.sol\n"
    )
    exe.chmod(0o755)
    out = tmp_path / "out"
    assert main(["run", "--problem", "P1a", "--solver", f"ampl:{exe}", "--out", str(out), "--json"]) == 0
    (record,) = read_records(out)
    assert record["status"] != "error", record["message"]
    assert record["solver_status"].startswith("fake: done") and record["solver_version"] == "fake 1.0"
    logs = list((out / "logs").iterdir())
    assert len(logs) == 1 and logs[0].parent == out / "logs"


# 2 -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "changes",
    [
        {"x": None, "objective": 0.5},
        {"x": [0.1, 0.2, 0.3], "objective": 0.5},
        {"status": "feasible", "x": None},
    ],
    ids=["optimal-without-point", "point-of-wrong-length", "feasible-without-point"],
)
def test_a_claim_without_a_point_is_never_taken(p1a_run, tmp_path, capsys, changes):
    run = edited(p1a_run, tmp_path, **changes)
    if isinstance(changes.get("x"), list):  # malformed: refused as bad input
        one_line_exit_2(capsys, ["verify", str(run)], "line 1", "x")
        one_line_exit_2(capsys, ["table", str(run)], "line 1", "x")
        return
    assert main(["verify", str(run)]) == 1
    assert "no point to check" in capsys.readouterr().out
    assert main(["table", str(run), "--table", "1", "--format", "csv"]) == 0
    table = capsys.readouterr().out
    assert "0.5" not in table and ",True," not in table  # no objective shown, nothing bold


# 6 -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("line", "key"),
    [
        ("[1, 2, 3]", "JSON object"),
        ('{"objective": 1e400}', "string"),
        ("MISSING_STATUS", "status"),
        ("OBJECTIVE_ABC", "objective"),
        ("CPU_SLOW", "cpu_s"),
        ("OBJECTIVE_INF", "objective"),
        ("ALL_NULL", "run_id"),
    ],
)
@pytest.mark.parametrize("command", ["table", "verify", "report"])
def test_malformed_records_are_one_line_and_exit_2(p1a_run, tmp_path, capsys, line, key, command):
    record = json.loads((p1a_run / "records.jsonl").read_text())
    variants = {
        "MISSING_STATUS": {k: v for k, v in record.items() if k != "status"},
        "OBJECTIVE_ABC": {**record, "objective": "abc"},
        "CPU_SLOW": {**record, "cpu_s": "slow"},
        "OBJECTIVE_INF": {**record, "objective": float("inf")},
        "ALL_NULL": dict.fromkeys(record),
    }
    text = json.dumps(variants[line]) if line in variants else line
    run = damaged(p1a_run, tmp_path, "GOOD", text)
    one_line_exit_2(capsys, [command, str(run)], "line 2", key)
    assert not (run / "report.md").exists()


def test_a_line_cut_short_in_the_middle_is_named(p1a_run, tmp_path, capsys):
    run = damaged(p1a_run, tmp_path, "GOOD", '{"run_id": "cut sh', "GOOD")
    records = read_records(run, warn=lambda message: None)
    assert len(records) == 2
    main(["verify", str(run)])  # the two whole records are the same solve: refused as two sweeps
    err = capsys.readouterr().err
    assert "line 2" in err and "cut it short" in err


def test_two_sweeps_in_one_directory_are_refused(p1a_run, tmp_path, capsys):
    run = damaged(p1a_run, tmp_path, "GOOD", "GOOD")
    for command in ("table", "verify"):
        one_line_exit_2(capsys, [command, str(run)], "two sweeps")


# 4 -----------------------------------------------------------------------------------------------
def test_bench_never_appends_a_second_sweep(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    out = tmp_path / "out"
    assert main(["bench", "--config", str(config), "--out", str(out)]) == 0
    one_line_exit_2(capsys, ["bench", "--config", str(config), "--out", str(out)], "--resume", "--force")
    assert len(read_records(out)) == 1
    assert main(["bench", "--config", str(config), "--out", str(out), "--resume"]) == 0
    assert len(read_records(out)) == 1  # nothing left to run
    assert main(["bench", "--config", str(config), "--out", str(out), "--force"]) == 0
    assert len(read_records(out)) == 1  # started over, not appended
    one_line_exit_2(
        capsys, ["bench", "--config", str(config), "--out", str(out), "--resume", "--force"], "one"
    )


# 5 -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('problems = ["P1a", "P1a"]\nsolvers = ["ipopt"]\n', "problems"),
        ('problems = ["P1a"]\nsolvers = ["ipopt", "ipopt"]\n', "solvers"),
        ('problems = ["P1b"]\ndts = [0.1, 0.1]\nsolvers = ["ipopt"]\n', "dts"),
        ('problems = ["P1a"]\nsolvers = []\n', "solvers"),
    ],
)
def test_config_entries_are_distinct_and_present(tmp_path, capsys, text, key):
    config = tmp_path / "c.toml"
    config.write_text(text)
    out = tmp_path / "out"
    one_line_exit_2(capsys, ["bench", "--config", str(config), "--out", str(out)], f"{config}: {key}")
    assert not (out / "records.jsonl").exists()


# 7 -----------------------------------------------------------------------------------------------
def test_every_export_format_offered_writes_its_file(tmp_path, capsys):
    from aros_bench.cli.app import export_command

    offered = next(p for p in export_command.params if p.name == "fmt").type.choices
    assert set(offered) == {"nl", "gms"}
    for fmt in offered:
        target = tmp_path / f"P2a.{fmt}"
        assert main(["export", "--problem", "P2a", "--format", fmt, "--out", str(target)]) == 0
        text = target.read_text()
        assert text.strip()
        if fmt == "gms":
            assert "SOLVE GAMS_MODEL USING nlp minimizing" in text


# 15 ----------------------------------------------------------------------------------------------
def test_files_are_written_with_the_usual_mode(p1a_run, tmp_path):
    import os

    mask = os.umask(0)
    os.umask(mask)
    expected = 0o666 & ~mask
    for name in ("records.jsonl", "records.csv"):
        assert (p1a_run / name).stat().st_mode & 0o777 == expected, name
    assert main(["report", str(p1a_run), "--out", str(tmp_path / "r.md")]) == 0
    for name in ("r.md", "r.html"):
        assert (tmp_path / name).stat().st_mode & 0o777 == expected, name


# 8 -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("limit", ["inf", "nan", "0", "-1"])
def test_time_limit_must_be_a_positive_finite_number(tmp_path, capsys, limit):
    out = tmp_path / "out"
    one_line_exit_2(
        capsys, ["run", "--problem", "P1a", "--time-limit", limit, "--out", str(out)], "--time-limit"
    )
    assert not out.exists()


# 9 -----------------------------------------------------------------------------------------------
def p1_text(obstacle_position: str | None = None) -> str:
    """P1.toml without its [reference], the obstacle moved if asked."""
    from aros_bench import problems_dir

    text = (problems_dir() / "P1.toml").read_text().split("[reference]")[0]
    if obstacle_position is not None:
        text = text.replace("position = [-430.0, 330.0, 1060.0]", f"position = {obstacle_position}")
    return text


def test_scene_values_must_be_in_a_sane_range(tmp_path, capsys):
    scene = tmp_path / "far.toml"
    scene.write_text(p1_text("[1e308, 330.0, 1060.0]"))
    one_line_exit_2(
        capsys, ["run", "--scene", str(scene), "--part", "a"], "obstacles[0].position[0]", "10000"
    )


def test_a_worker_that_raises_reports_the_exception():
    from aros_bench.sweep.worker import in_child

    def work() -> str:
        raise ValueError("the kinematics overflowed")

    outcome = in_child(work, limit_s=10.0, memory_cap=4 << 30)
    assert outcome.error == "ValueError: the kinematics overflowed"
    assert outcome.payload == "" and not outcome.timed_out


def test_a_row_that_is_not_a_number_is_violated(scenes):
    import numpy as np

    from aros_bench.judge.independent import verify_point
    from aros_bench.problem.instance import final_posture_instance

    x = np.full(11, np.nan)
    check = verify_point(final_posture_instance(scenes["P1"]), x)
    assert not check.feasible and check.max_violation == float("inf")


# 10 ----------------------------------------------------------------------------------------------
def test_huge_plans_are_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "out"
    one_line_exit_2(
        capsys, ["run", "--problem", "P1a", "--starts", "1000000000", "--out", str(out)], "--force"
    )
    assert not out.exists()
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\nstarts = 10000000000\n')
    one_line_exit_2(capsys, ["bench", "--config", str(config), "--out", str(out)], "10,000,000,000 solves")


def test_bench_dry_run_prints_the_plan_and_writes_nothing(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P1b"]\ndts = [0.1, 0.05]\nsolvers = ["ipopt", "snopt"]\nstarts = 2\n'
        "time_limit_s = 30\n"
    )
    out = tmp_path / "out"
    capsys.readouterr()
    assert main(["bench", "--config", str(config), "--out", str(out), "--dry-run", "-j", "2"]) == 0
    captured = capsys.readouterr()
    assert "12 solves" in captured.err  # (P1a + P1b at two Δ) × 2 solvers × 2 starts
    assert "at most about 3.5 min at -j 2" in captured.err  # 12 × (30 s + 5 s grace) / 2
    assert captured.out.count("ipopt") == 3 and not out.exists()


# 11 ----------------------------------------------------------------------------------------------
def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a", "P2a"]\nsolvers = ["ipopt"]\n')
    capsys.readouterr()
    assert main(["bench", "--config", str(config), "--out", str(tmp_path / "out")]) == 0
    err = capsys.readouterr().err
    assert "sweep: 2 solves to run" in err
    assert "[1/2] " in err and "[2/2] " in err and "P2a ipopt s0 r0: " in err
    assert "\x1b[" not in err  # no terminal control codes


# 12 ----------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scene_without_reference(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("scene")
    (folder / "mine.toml").write_text(p1_text().replace('name = "P1"', 'name = "mine"'))
    return folder / "mine.toml"


def test_export_and_plot_take_the_reference_path_as_run_does(scene_without_reference, tmp_path):
    target = tmp_path / "mine_b.nl"
    args = ["--scene", str(scene_without_reference), "--part", "b", "--dt", "0.1"]
    assert main(["export", *args, "--format", "nl", "--out", str(target)]) == 0
    assert target.is_file()
    assert main(["plot", *args, "--out", str(tmp_path / "fig")]) == 0
    assert len(list((tmp_path / "fig").glob("*.png"))) == 4  # scene, joints, speed, margins


def test_reference_command_writes_the_table(scene_without_reference, tmp_path, capsys):
    scene = tmp_path / scene_without_reference.name
    shutil.copy(scene_without_reference, scene)
    assert main(["reference", str(scene)]) == 0
    text = scene.read_text()
    assert "[reference]" in text and "theta_f_deg" in text
    from aros_bench.problem.scene import load_scene

    assert load_scene(scene).reference is not None


def test_nothing_solved_says_why_and_exits_1(tmp_path, capsys):
    capsys.readouterr()
    code = main(["run", "--problem", "P1a", "--solver", "couenne", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 1
    assert "P1a couenne: not_installed:" in err and "nothing was solved" in err


def test_an_obstacle_on_the_target_is_warned_about(tmp_path, capsys):
    scene = tmp_path / "on.toml"
    scene.write_text(p1_text("[-600.0, 500.0, 1075.0]"))  # the column's own centre
    capsys.readouterr()
    main(["export", "--scene", str(scene), "--part", "a", "--format", "nl", "--out", str(tmp_path / "a.nl")])
    err = capsys.readouterr().err
    assert "aros-bench: warning: " in err and "obstacle O1 overlaps the target column" in err


def test_coordinates_in_metres_are_warned_about(tmp_path, capsys):
    scene = tmp_path / "m.toml"
    text = p1_text().replace("[-600.0, 500.0, 1075.0]", "[-0.6, 0.5, 1.075]")
    text = text.replace("[25.0, 25.0, 75.0]", "[0.025, 0.025, 0.075]").replace(
        "[40.0, 40.0, 60.0]", "[0.04, 0.04, 0.06]"
    )
    scene.write_text(text.replace("[-430.0, 330.0, 1060.0]", "[-0.43, 0.33, 1.06]"))
    capsys.readouterr()
    args = ["export", "--scene", str(scene), "--part", "a", "--format", "nl", "--out", str(tmp_path / "m.nl")]
    one_line_exit_2(capsys, args, "out of reach", "look like metres")


# 16 ----------------------------------------------------------------------------------------------
def test_run_takes_jobs(tmp_path, capsys):
    out = tmp_path / "out"
    assert (
        main(["run", "--problem", "P1a", "--solver", "ipopt", "--starts", "2", "-j", "2", "--out", str(out)])
        == 0
    )
    records = read_records(out)
    assert sorted(r["start"] for r in records) == [0, 1] and {r["jobs"] for r in records} == {2}
    one_line_exit_2(capsys, ["run", "--problem", "P1a", "-j", "0", "--out", str(tmp_path / "o2")], "-j")


def test_a_fine_grid_says_what_it_will_cost(tmp_path, scenes):
    from aros_bench.models.catalog import resolve_instance
    from aros_bench.sweep.config import ProblemSpec, SweepConfig
    from aros_bench.sweep.runner import Sweep

    config = SweepConfig(None, (ProblemSpec("P1b", None, "b"),), (0.001,), ("ipopt",))
    notes: list[str] = []
    sweep = Sweep(config, tmp_path, 1, None, False, note=notes.append)
    sweep._say_cost(resolve_instance(scenes["P1"], "b", 0.001))
    sweep._say_cost(resolve_instance(scenes["P1"], "b", 0.025))  # small: nothing to say
    assert len(notes) == 1 and "N_T = 1000" in notes[0] and "GiB" in notes[0]


# 13 ----------------------------------------------------------------------------------------------
def test_configs_and_baseline_are_found_outside_a_checkout(tmp_path, monkeypatch):
    from aros_bench.report.regress import read_baseline
    from aros_bench.sweep.config import load_config

    monkeypatch.chdir(tmp_path)  # no configs/ or results/ here
    assert load_config(Path("configs/ci.toml")).solvers
    assert load_config(Path("configs/paper.toml")).problems
    assert len(read_baseline(Path("results/baseline.csv"))) > 0
    with pytest.raises(Exception, match="no such file"):
        load_config(Path("configs/no-such.toml"))


def test_package_data_lists_configs_and_the_baseline():
    import tomllib

    data = tomllib.loads((REPO / "pyproject.toml").read_text())
    setuptools = data["tool"]["setuptools"]
    assert setuptools["package-dir"]["aros_bench.configs"] == "configs"
    assert setuptools["package-dir"]["aros_bench.results"] == "results"
    assert setuptools["package-data"]["aros_bench.results"] == ["baseline.csv"]
    assert "aros_bench.configs" in setuptools["packages"]


# 17 ----------------------------------------------------------------------------------------------
def test_small_ones(p1a_run, tmp_path, capsys):
    record = read_records(p1a_run)[0]
    assert record["scene_file"] == "problems/P1.toml"  # valid on any clone
    assert record["schema_version"] == SCHEMA_VERSION == 7
    assert main(["verify", str(p1a_run)]) == 0
    assert "dt=None" not in capsys.readouterr().out
    assert main(["table", str(p1a_run)]) == 0
    table = capsys.readouterr().out
    assert "Table 1." in table and "No Pb records" not in table  # a Pa-only run shows Table 1 alone
    baseline = (REPO / "results" / "baseline.csv").read_text()
    assert "0.10000000000000001" not in baseline and ",0.1," in baseline


def test_a_full_disk_says_how_to_go_on(monkeypatch, capsys, tmp_path):
    import errno

    import aros_bench.sweep.request as run_module

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(run_module, "execute", full)
    one_line_exit_2(
        capsys, ["run", "--problem", "P1a", "--out", str(tmp_path / "o")], "No space left", "--resume"
    )


# 3 -----------------------------------------------------------------------------------------------
def test_interrupting_a_sweep_kills_ampl_solvers_and_removes_their_files(tmp_path):
    import os
    import signal
    import subprocess
    import sys

    pids = tmp_path / "pids"
    exe = tmp_path / "sleeper"
    # an AMPL-protocol solver that starts a child and waits on it, as a real one computing would
    exe.write_text(
        '#!/bin/sh\n[ "$1" = problem.nl ] || { echo sleeper; exit 0; }\n'
        f'echo $$ >> "{pids}"\nsleep 120 &\necho $! >> "{pids}"\nwait\n'
    )
    exe.chmod(0o755)
    config = tmp_path / "c.toml"
    config.write_text(f'problems = ["P1a"]\nsolvers = ["ampl:{exe}"]\ntime_limit_s = 100\n')
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    env = {**os.environ, "TMPDIR": str(scratch)}
    out = tmp_path / "o"
    command = [sys.executable, "-m", "aros_bench", "bench", "--config", str(config), "--out", str(out)]
    proc = subprocess.Popen(
        command,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=sigint_default,
    )

    def both_started() -> list[Process]:
        text = pids.read_text() if pids.exists() else ""
        found = text.split()
        return [process(int(pid)) for pid in found] if len(found) == 2 and text.endswith("\n") else []

    started = wait_for("the solver and its child to write their pids", both_started, proc)
    assert all(p.alive for p in started)
    assert any(scratch.iterdir()), "the worker's scratch folder (holding problem.nl) should exist"
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the sweep to exit after SIGINT")
    assert proc.returncode == 130, err
    wait_for(
        "every process the solve started to die with it",
        lambda: not any(p.alive for p in started),
        timeout_s=60,
    )
    assert not list(scratch.iterdir()), "and its temporary files go"
    assert not read_records(out), "an interrupted solve leaves no record"


def test_messages_name_a_scene_file_as_it_was_given(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    Path("s.toml").write_text(p1_text().replace("[25.0, 25.0, 75.0]", "[250.0, 250.0, 75.0]"))
    err = one_line_exit_2(capsys, ["run", "--scene", "s.toml", "--part", "a"], "does not fit the hand")
    assert err.startswith("aros-bench: error: s.toml: target.half_size") and str(tmp_path) not in err


# review of the hardening: what a second fault campaign found -------------------------------------
@pytest.mark.parametrize(
    ("change", "key"),
    [
        ('"objective": 1' + "0" * 400, "objective"),
        ('"solver": "\\ud800"', "solver"),
        ('"M": 1' + "0" * 30, "M"),
        ({"dense_where": {"tau": "x"}}, "dense_where"),
        ({"provenance": {"packages": "x"}}, "provenance"),
    ],
)
def test_more_malformed_records(p1a_run, tmp_path, capsys, change, key):
    if isinstance(change, dict):
        run = edited(p1a_run, tmp_path, **change)
    else:  # what json.dumps would never write: edit the text
        text = (p1a_run / "records.jsonl").read_text().strip()
        field = change.split(":")[0]
        start = text.index(field + ":")
        end = text.index(", ", start)
        run = damaged(p1a_run, tmp_path, text[:start] + change + text[end:])
    for command in ("table", "verify", "report"):
        one_line_exit_2(capsys, [command, str(run)], "line 1", key)


def test_a_pb_record_needs_its_grid_and_final_posture(tmp_path, capsys):
    out = tmp_path / "b"
    assert main(["run", "--problem", "P1b", "--dt", "0.5", "--solver", "ipopt", "--out", str(out)]) == 0
    cases = (({"theta_f": None}, "theta_f"), ({"dt": None}, "dt"), ({"dt": 0.3}, "dt"))
    for number, (changes, key) in enumerate(cases):
        run = edited(out, tmp_path / str(number), **changes)
        one_line_exit_2(capsys, ["table", str(run)], "line 1", key)


def test_run_and_regress_never_append_to_a_run(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "--problem", "P1a", "--out", str(out)]) == 0
    one_line_exit_2(
        capsys, ["run", "--problem", "P1a", "--out", str(out)], "already holds records", "--force"
    )
    assert main(["run", "--problem", "P1a", "--out", str(out), "--force"]) == 0
    assert len(read_records(out)) == 1
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    args = ["regress", "--config", str(config), "--out", str(out)]
    one_line_exit_2(capsys, args, "already holds records")


def test_one_grid_spelled_twice_is_refused(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1b"]\ndts = [0.5, 0.50000000001]\nsolvers = ["ipopt"]\n')
    one_line_exit_2(capsys, ["bench", "--config", str(config), "--out", str(tmp_path / "o")], "same as 0.5")


def test_resume_with_other_options_is_refused(tmp_path, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n')
    out = tmp_path / "o"
    assert main(["bench", "--config", str(config), "--out", str(out)]) == 0
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\n[options.ipopt]\nmax_iter = 2\n')
    one_line_exit_2(
        capsys, ["bench", "--config", str(config), "--out", str(out), "--resume"], "other options"
    )
    assert len(read_records(out)) == 1


def test_reference_replaces_a_commented_header(scene_without_reference, tmp_path):
    scene = tmp_path / "c.toml"
    text = scene_without_reference.read_text()
    scene.write_text(text + "\n[reference]  # from an older solve\ntheta_f_deg = [0,0,0,0,0,0,0,0,0,0,0]\n")
    assert main(["reference", str(scene)]) == 0
    from aros_bench.problem.scene import load_scene

    assert scene.read_text().count("[reference]") == 1 and load_scene(scene).reference is not None


def test_log_names_never_collide():
    from aros_bench.judge.solve import log_file_name

    names = {log_file_name("P1a", None, s, 0, 0) for s in ("ampl:/a/b_c", "ampl:/a_b/c", "ampl:a/b/c")}
    assert len(names) == 3
    assert len(log_file_name("P1b", 0.1, "ampl:/" + "x" * 400, 0, 0)) < 120


def test_abandoning_a_worker_already_reaped_is_harmless():
    from aros_bench.sweep.worker import Worker

    worker = Worker.start(lambda: "done", limit_s=10.0, memory_cap=4 << 30)
    outcome = wait_for("the worker to end", worker.poll)
    assert outcome.payload == "done"
    worker.abandon()  # the interrupt came after the worker was reaped: no ECHILD, no double close
