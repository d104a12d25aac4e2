"""A sweep run twice gives the same objectives, and Ctrl-C during a sweep keeps the finished records
whole for --resume to complete (docs/harness.md)."""

import json
import math
import signal

from support.cli import aros, start
from support.interruptible import finish, solve_workers, wait_for

from aros_bench.store.reading import read_records
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep

DETERMINISTIC = ["ipopt", "ipopt-lbfgs", "uno-filtersqp", "scipy-slsqp", "nlopt-slsqp", "snopt", "bonmin"]


def test_same_sweep_twice_gives_the_same_objectives(tmp_path):
    config_file = tmp_path / "c.toml"
    config_file.write_text(
        'problems = ["P2a", "P4a", "P1b"]\ndts = [0.1]\nsolvers = ' + json.dumps(DETERMINISTIC) + "\n"
    )
    config = load_config(config_file)
    runs = []
    for name in ("one", "two"):
        Sweep(config, tmp_path / name, jobs=1, repeats=None, resume=False).execute()
        runs.append({(r["problem"], r["solver"]): r for r in read_records(tmp_path / name)})
    assert runs[0].keys() == runs[1].keys() and len(runs[0]) == 3 * len(DETERMINISTIC)
    for key, first in runs[0].items():
        second = runs[1][key]
        if "time_limit" in (first["status"], second["status"]):
            continue
        assert first["status"] == second["status"], key
        if first["objective"] is None:
            assert second["objective"] is None, key
        else:
            assert math.isclose(first["objective"], second["objective"], rel_tol=1e-12, abs_tol=1e-12), key


def test_ctrl_c_keeps_finished_records_and_resume_completes(tmp_path):
    config_file = tmp_path / "c.toml"
    # six solves of seconds each (scipy-trust-constr takes its whole limit on P1a and P4b): the 4th,
    # P2a's, is still running when the interrupt comes; 4 CPU seconds each at most, for --resume
    # runs the rest again on a machine that may be loaded (the statuses are not what is checked)
    config_file.write_text(
        'problems = ["P1a", "P2a", "P4b"]\ndts = [0.025]\n'
        'solvers = ["ipopt", "scipy-trust-constr"]\ntime_limit_s = 4\n'
    )
    out = tmp_path / "run"
    command = ["bench", "--config", config_file, "--out", out]
    proc = start(*command)  # a real process: it is sent SIGINT

    def running_a_4th() -> list:
        return solve_workers(proc.pid) if len(read_records(out)) >= 3 else []

    workers = wait_for("3 records and the solve worker of a 4th job", running_a_4th, proc)
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the sweep to exit after SIGINT")
    assert proc.returncode == 130, err
    assert "Traceback" not in err, err
    kept = read_records(out)
    assert 3 <= len(kept) < 6
    lines = (out / "records.jsonl").read_text().splitlines()
    assert all(json.loads(line) for line in lines)  # every line whole
    assert not [w for w in workers if w.alive], "a solve worker outlived the sweep"
    resumed = aros(*command, "--resume")
    assert resumed.code == 0, resumed.err
    final = read_records(out)
    keys = [(r["problem"], r["N_T"], r["solver"]) for r in final]
    assert len(final) == 6 and len(set(keys)) == 6
