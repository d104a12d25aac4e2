"""The reference final posture θf (judge/reference.py): the [reference] of a scene, `aros-bench reference`
that writes it, and what a Pb does without one or with one gone stale."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO
from support.scenes import p1_text

from aros_bench.judge.independent import verify_point
from aros_bench.judge.reference import reference_final_posture
from aros_bench.problem.instance import final_posture_instance
from aros_bench.store.reading import read_records

BEST_KNOWN_PA = {"P1": 1.025086, "P2": 1.321356, "P3": 6.815423, "P4": 6.815423}  # docs/model.md §12


@pytest.fixture(scope="module")
def scene_without_reference(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("scene")
    (folder / "mine.toml").write_text(p1_text().replace('name = "P1"', 'name = "mine"'))
    return folder / "mine.toml"


def test_export_and_plot_take_the_reference_path_as_run_does(scene_without_reference, tmp_path):
    target = tmp_path / "mine_b.nl"
    args = ["--scene", str(scene_without_reference), "--part", "b", "--dt", "0.1"]
    assert aros("export", *args, "--format", "nl", "--out", target).code == 0
    assert target.is_file()
    assert aros("plot", *args, "--out", tmp_path / "fig").code == 0
    assert len(list((tmp_path / "fig").glob("*.png"))) == 4  # scene, joints, speed, margins


def test_reference_command_writes_the_table(scene_without_reference, tmp_path):
    scene = tmp_path / scene_without_reference.name
    shutil.copy(scene_without_reference, scene)
    assert aros("reference", scene).code == 0
    text = scene.read_text()
    assert "[reference]" in text and "theta_f_deg" in text
    from aros_bench.problem.scene import load_scene

    assert load_scene(scene).reference is not None


def test_reference_replaces_a_commented_header(scene_without_reference, tmp_path):
    scene = tmp_path / "c.toml"
    text = scene_without_reference.read_text()
    scene.write_text(text + "\n[reference]  # from an older solve\ntheta_f_deg = [0,0,0,0,0,0,0,0,0,0,0]\n")
    assert aros("reference", scene).code == 0
    from aros_bench.problem.scene import load_scene

    assert scene.read_text().count("[reference]") == 1 and load_scene(scene).reference is not None


def test_a_stale_reference_blocks_only_the_pb_and_names_the_fix(tmp_path):
    """Item 5: with the target moved, [reference] no longer holds, but Pa does not use it."""
    text = (REPO / "problems" / "P1.toml").read_text()
    moved = tmp_path / "moved.toml"
    moved.write_text(text.replace("position = [-600.0, 500.0, 1075.0]", "position = [-600.0, 450.0, 1075.0]"))
    assert aros("run", "--scene", moved, "--part", "a", "--out", tmp_path / "a").code == 0
    refused = aros("run", "--scene", moved, "--part", "b", "--dt", "0.1", "--out", tmp_path / "b")
    assert_one_line_exit_2(refused, "not a feasible final posture", f"aros-bench reference {moved}")


def test_reference_takes_its_solver_starts_and_limit(tmp_path):
    """Item 13: `reference --solver --starts --time-limit`; the file says how θf was obtained."""
    scene = tmp_path / "mine.toml"
    shutil.copy("problems/P2.toml", scene)
    args = ["reference", str(scene), "--solver", "uno-filtersqp", "--starts", "2", "--time-limit", "10"]
    assert aros(*args).code == 0
    assert "--solver uno-filtersqp --starts 2" in scene.read_text()
    before = scene.read_text()
    assert aros("reference", scene, "--solver", "nosuch").code == 2
    assert aros("reference", scene, "--time-limit", "-1").code == 2
    assert scene.read_text() == before


@pytest.mark.parametrize("name", ["P1", "P2", "P3", "P4"])
def test_stored_reference_is_a_verified_optimal_final_posture(scenes, name):
    scene = scenes[name]
    instance = final_posture_instance(scene)
    check = verify_point(instance, scene.reference.theta_f_rad)
    assert check.feasible, check.worst_row
    assert check.objective <= BEST_KNOWN_PA[name] + 1e-6


@pytest.mark.parametrize("name", ["P1", "P3"])
def test_re_solving_reproduces_the_reference(scenes, name):
    scene = scenes[name]
    solve = reference_final_posture(scene, f"--problem {name}a")
    assert solve.theta_f_rad is not None
    np.testing.assert_allclose(solve.theta_f_rad, scene.reference.theta_f_rad, atol=1e-6)
    assert scene.reference.obtained.startswith(f"aros-bench run --problem {name}a --solver ipopt --starts 16")


def _scene_without_reference(tmp_path, enclosed: bool):
    text = (REPO / "problems" / "P3.toml").read_text()
    text = text[: text.index("[reference]")]
    if enclosed:  # a box around the wheel: no final posture exists
        text += (
            '\n[[obstacles]]\nname = "box"\nposition = [-560.0, 420.0, 1020.0]\n'
            "half_size = [150.0, 150.0, 150.0]\n"
        )
    path = tmp_path / ("enclosed.toml" if enclosed else "free.toml")
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["run", "bench"])
def test_pb_of_a_scene_without_reference(tmp_path, command):
    free, enclosed = _scene_without_reference(tmp_path, False), _scene_without_reference(tmp_path, True)
    for scene, expect_skipped in ((free, False), (enclosed, True)):
        out = tmp_path / f"{command}-{scene.stem}"
        if command == "run":
            args = [
                "run",
                "--scene",
                str(scene),
                "--part",
                "b",
                "--dt",
                "0.25",
                "--solver",
                "ipopt",
                "--solver",
                "uno-filtersqp",
                "--out",
                str(out),
            ]
        else:
            config = tmp_path / f"{scene.stem}.toml.sweep"
            config.write_text(
                f'problems = ["{scene}:b"]\ndts = [0.5, 0.25]\nsolvers = ["ipopt", "uno-filtersqp"]\n'
            )
            args = ["bench", "--config", str(config), "--out", str(out)]
        result = aros(*args)
        assert result.code == (1 if expect_skipped else 0), result.output  # 1: nothing was solved
        records = read_records(out)
        assert len(records) == (2 if command == "run" else 4)
        if expect_skipped:
            assert "reference Pa solve" in result.output and "nothing was solved" in result.output
            assert {r["status"] for r in records} == {"skipped"}
            assert all("reference Pa solve" in r["message"] and r["theta_f"] is None for r in records)
        else:
            assert all(r["status"] != "skipped" and len(r["theta_f"]) == 11 for r in records)
            assert all(r["M"] == 21 + (r["N_T"] - 1) * (20 + 21 * 2) for r in records)
