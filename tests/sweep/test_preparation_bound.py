"""A preparation's cost is said before it starts and refused above its bound without --force; a
preparation runs under that bound; SIGTERM stops one at once, even inside casadi (issue 22 item 26).

Every wait is for an event (the command's exit, a line on stderr, CPU spent), never for a time,
with deadlines generous enough for a machine whose two cores are both busy."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import tomllib
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2, start
from support.interruptible import process, wait_for

from aros_bench import problems_dir
from aros_bench.models.catalog import resolve_instance
from aros_bench.nlp import cache
from aros_bench.problem.scene import load_scene
from aros_bench.sweep import prep_bound, prep_cost

PROMPT_S = 10.0  # SIGTERM to exit: about a second here when idle; the point is that it is not 95 s


def scene_with(tmp_path: Path, obstacles: int) -> Path:
    """P4's scene with `obstacles` 10 mm cubes added far below the table (rows, never binding)."""
    text = (problems_dir() / "P4.toml").read_text()
    theta_f = tomllib.loads(text)["reference"]["theta_f_deg"]
    boxes = "".join(
        f'[[obstacles]]\nname = "X{i}"\nposition = [{-2000 - 30 * (i % 10)}.0, {-2000 - 30 * (i // 10)}.0, '
        "-500.0]\nrpy = [0.0, 0.0, 0.0]\nhalf_size = [10.0, 10.0, 10.0]\n"
        for i in range(obstacles)
    )
    path = tmp_path / f"many{obstacles}.toml"
    path.write_text(
        text.split("[[obstacles]]")[0] + boxes + f"[reference]\ntheta_f_deg = {json.dumps(theta_f)}\n"
    )
    return path


def test_a_thousand_obstacle_pb_is_refused_without_force(tmp_path):
    """Whatever the engine (a compile of 1001 objects, or the flat SX path), Δ = 0.05 is estimated
    far past the 300 s bound: one line naming the estimate and --force, exit 2, nothing written."""
    scene = scene_with(tmp_path, 1000)
    config = tmp_path / "big.toml"
    config.write_text(f'problems = ["{scene}:b"]\ndts = [0.05]\nsolvers = ["ipopt"]\n')
    out = tmp_path / "out"
    for refused in (
        aros("run", "--scene", scene, "--part", "b", "--dt", "0.05", "--out", out),
        aros("bench", "--config", config, "--out", out),
    ):
        line = assert_one_line_exit_2(refused, "N_T = 20", "s CPU", "--force")
        assert line.startswith("aros-bench: error: preparing"), line
    assert not out.exists()
    dry = aros("bench", "--config", config, "--dry-run")
    assert dry.code == 0 and "refuses it without --force" in dry.err, dry.err


def test_the_estimate_grows_with_objects_and_instants(tmp_path):
    small, big = (load_scene(scene_with(tmp_path, k)) for k in (2, 200))
    cost = prep_cost.instance_cost
    for part, steps in (("a", None), ("b", 10), ("b", 40)):
        assert cost(small, part, steps).cpu_s < cost(big, part, steps).cpu_s
    assert cost(big, "b", 10).mb < cost(big, "b", 40).mb
    assert prep_cost.prepare_bound_s(60.0) == prep_cost.PREPARE_MIN_S
    fine = cost(big, "b", 40)
    assert prep_cost.prepare_bound_s(60.0, fine, forced=True) >= 2 * fine.cpu_s


def test_sigterm_during_a_long_preparation_ends_it_at_once(tmp_path):
    """A --force run of a 300-obstacle Pb on the flat SX path (about a minute of casadi's C++);
    SIGTERM once it has said it is preparing and spent 5 s of CPU since: it exits within PROMPT_S,
    with no record."""
    scene = scene_with(tmp_path, 300)
    out = tmp_path / "out"
    args = ("run", "--scene", str(scene), "--part", "b", "--dt", "0.1", "--force", "--out", str(out))
    proc = start(*args, env={"AROS_BENCH_ENGINE": "sx"})  # a real process: it is sent SIGTERM
    me, ticks, lines = process(proc.pid), os.sysconf("SC_CLK_TCK"), []
    reader = threading.Thread(target=lambda: lines.extend(proc.stderr or []), daemon=True)
    reader.start()

    def cpu_s() -> float:
        fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / ticks

    wait_for("the note that preparing begins", lambda: any("note: preparing" in ln for ln in lines), proc)
    noted = cpu_s()
    wait_for("5 s of CPU spent preparing", lambda: cpu_s() > noted + 5, proc)
    began = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    try:
        proc.wait(timeout=300)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("the command did not exit within 300 s of SIGTERM")
    took = time.monotonic() - began
    reader.join(timeout=60)
    err = "".join(lines)
    assert took <= PROMPT_S, f"SIGTERM took {took:.1f} s; stderr: {err}"
    assert proc.returncode == 130 and "aros-bench: interrupted" in err and "Traceback" not in err, err
    assert not me.alive
    assert not (out / "records.jsonl").exists() and not (out / "records.csv").exists()


def test_a_preparation_past_its_bound_is_stopped(monkeypatch, tmp_path):
    """CPU spent past the bound: PreparationStopped (a one-line UserError) within a turn or two."""
    release = threading.Event()

    def spin(instance):
        while not release.is_set():
            sum(range(10_000))
        raise RuntimeError("released")

    monkeypatch.setattr(prep_bound, "prepare", spin)
    monkeypatch.setattr(prep_bound, "known_prepared", lambda instance: None)  # not one an earlier test left
    instance = resolve_instance(load_scene(problems_dir() / "P1.toml"), "b", 0.1)
    try:
        with pytest.raises(prep_bound.PreparationStopped, match=r"bound of 0\.5 s CPU; try less") as caught:
            prep_bound.prepared_within(instance, 0.5, advice="try less")
    finally:
        release.set()
    assert "\n" not in str(caught.value) and "P1b Δ=0.1 (N_T = 10, 2 objects)" in str(caught.value)


def test_a_stuck_compile_is_stopped_at_the_backstop_and_leaves_nothing(monkeypatch, tmp_path):
    """A compiler that waits without CPU: stopped at the wall-clock backstop of the bound, killed with
    its session, its build folder removed."""
    pid_file = tmp_path / "cc.pid"
    stuck = tmp_path / "stuckcc"
    stuck.write_text(
        f"#!{sys.executable}\nimport os, sys, time\n"
        "if '--version' in sys.argv: print('stuckcc 1.0'); sys.exit(0)\n"
        f"open({str(pid_file)!r}, 'w').write(str(os.getpid()))\ntime.sleep(600)\n"
    )
    stuck.chmod(0o755)
    root = tmp_path / "cache"
    monkeypatch.setenv("CC", str(stuck))
    monkeypatch.setenv(cache.CACHE_ENV, str(root))
    monkeypatch.setattr(cache, "_IDENTITIES", {})
    monkeypatch.setattr(prep_bound, "prepare", lambda instance: cache.library("demo", "int x;"))
    monkeypatch.setattr(prep_bound, "known_prepared", lambda instance: None)  # not one an earlier test left
    # the backstop, reached as soon as the compiler runs (it spends no CPU, so only the backstop ends it)
    monkeypatch.setattr(prep_bound, "kill_deadline_s", lambda limit_s: 0.0 if pid_file.is_file() else 1e9)
    instance = resolve_instance(load_scene(problems_dir() / "P1.toml"), "b", 0.1)
    with pytest.raises(prep_bound.PreparationStopped, match="bound of 1 s CPU"):
        prep_bound.prepared_within(instance, 1.0)
    compiler = process(int(pid_file.read_text()))
    wait_for("the stopped compiler to be gone", lambda: not compiler.alive, timeout_s=60)
    assert [p.name for p in root.iterdir()] == [], "its build folder was left behind"
