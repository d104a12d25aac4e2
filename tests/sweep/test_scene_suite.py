"""`aros-bench scenes generate` (issue 13): deterministic for a seed, candidates kept only with an
optimal reference Pa solve, rejections counted, bad input refused before anything is written, and
the committed problems/suite loads with its [reference] on every scene."""

import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO

from aros_bench import problems_dir
from aros_bench.judge.independent import ends_violated
from aros_bench.judge.reference import ReferenceSolve
from aros_bench.models.catalog import resolve_scene
from aros_bench.problem import generate
from aros_bench.problem.instance import bounce_posture_instance
from aros_bench.problem.motion import time_grid
from aros_bench.sweep import suite as suite_module
from aros_bench.sweep.config import load_config

SUITE = problems_dir() / "suite"


def generate_into(out: Path, *args: str) -> tuple[int, str]:
    ran = aros("scenes", "generate", *args, "--out", out)
    return ran.code, ran.err


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def seed0(tmp_path_factory):
    out = tmp_path_factory.mktemp("seed0") / "suite"
    code, err = generate_into(out, "--n", "2", "--seed", "0")
    assert code == 0, err
    return out, err


def test_a_suite_has_n_loadable_scenes_and_a_readme(seed0):
    out, err = seed0
    assert sorted(contents(out)) == ["README.md", "s000.toml", "s001.toml"]
    for number in (0, 1):
        scene, _ = resolve_scene(None, out / f"s{number:03d}.toml", "b")  # validates [reference]
        assert scene.name == f"S{number:03d}" and scene.reference is not None
        assert "--scene " + f"s{number:03d}.toml" in scene.reference.obtained
    assert err.strip().splitlines()[-1].startswith(f"2 scenes written to {out}; ")
    assert "s000.toml: candidate " in err


def test_the_same_seed_regenerates_the_same_bytes_and_force_replaces_the_scenes(seed0, tmp_path):
    first, _ = seed0
    again = tmp_path / "again"
    shutil.copytree(first, again)
    (again / "s000.toml").write_text("garbage")  # regenerated, not kept
    (again / "s007.toml").write_text("stale scene of a larger suite")
    (again / "notes.txt").write_text("not a scene")
    code, err = generate_into(again, "--n", "2", "--seed", "0", "--force")
    assert code == 0, err
    made = contents(again)
    assert sorted(made) == ["README.md", "notes.txt", "s000.toml", "s001.toml"]
    expected = contents(first)
    for name in ("s000.toml", "s001.toml"):
        assert made[name] == expected[name], name
    assert made["README.md"] == expected["README.md"].replace(str(first).encode(), str(again).encode())


def test_another_seed_gives_another_suite(seed0, tmp_path):
    first, _ = seed0
    code, err = generate_into(tmp_path / "other", "--n", "1", "--seed", "1")
    assert code == 0, err
    other = (tmp_path / "other" / "s000.toml").read_text()
    assert "seed 1," in other
    assert other != (first / "s000.toml").read_text()


def test_the_drawing_depends_on_the_seed_only():
    def texts(seed):
        rng = np.random.default_rng(seed)
        return [generate.scene_text(generate.draw_candidate(rng, seed, k), "S") for k in range(5)]

    assert texts(3) == texts(3)
    assert texts(3) != texts(4)


def test_a_rejected_candidate_is_counted(monkeypatch, tmp_path):
    real = suite_module.reference_final_posture
    calls = []

    def first_fails(scene, flag, *args, **kwargs):
        calls.append(scene.name)
        if len(calls) == 1:
            return ReferenceSolve(None, "cmd", "the reference Pa solve found no optimal final posture", [])
        return real(scene, flag, *args, **kwargs)

    monkeypatch.setattr(suite_module, "reference_final_posture", first_fails)
    code, err = generate_into(tmp_path / "out", "--n", "1", "--seed", "0")
    assert code == 0, err
    summary = err.strip().splitlines()[-1]
    out = tmp_path / "out"
    assert summary == f"1 scene written to {out}; 1 candidate rejected: 1 no optimal final posture"
    text = (tmp_path / "out" / "s000.toml").read_text()
    index = int(re.search(r"candidate (\d+)", text)[1])
    assert index >= 1 and len(calls) == 2
    assert "1 no optimal final posture" in (tmp_path / "out" / "README.md").read_text()


def test_the_candidate_cap_fails_clearly_and_writes_nothing(monkeypatch, tmp_path):
    def never(scene, flag, *args, **kwargs):
        return ReferenceSolve(None, "cmd", "no", [])

    monkeypatch.setattr(suite_module, "reference_final_posture", never)
    code, err = generate_into(tmp_path / "out", "--n", "1", "--seed", "0")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1
    assert "stopped after 20 candidates with 0 of 1 scenes kept" in lines[0]
    assert not (tmp_path / "out").exists()


BAD_INPUT = [
    ["--n", "0", "--seed", "0", "--out", "{tmp}/new"],
    ["--n", "-3", "--seed", "0", "--out", "{tmp}/new"],
    ["--n", "10001", "--seed", "0", "--out", "{tmp}/new"],
    ["--n", "2", "--seed", "-1", "--out", "{tmp}/new"],
    ["--n", "two", "--seed", "0", "--out", "{tmp}/new"],
    ["--seed", "0", "--out", "{tmp}/new"],
    ["--n", "2", "--seed", "0"],
    ["--n", "2", "--seed", "0", "--out", "{tmp}/file"],
    ["--n", "2", "--seed", "0", "--out", "{tmp}/file/below"],
    ["--n", "2", "--seed", "0", "--out", "{tmp}/full"],
    ["--n", "2", "--seed", "0", "--out", "/proc/aros-bench-cannot-write"],
]


def snapshot(tmp: Path) -> dict[str, bytes]:
    return {str(p.relative_to(tmp)): p.read_bytes() if p.is_file() else b"/" for p in sorted(tmp.rglob("*"))}


@pytest.mark.parametrize("args", BAD_INPUT, ids=" ".join)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, args):
    (tmp_path / "file").write_text("x")
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("x")
    before = snapshot(tmp_path)
    assert_one_line_exit_2(aros("scenes", "generate", *(a.format(tmp=tmp_path) for a in args)))
    assert snapshot(tmp_path) == before, args


def box(name, x, y, half=(40.0, 40.0, 60.0)):
    return generate.Box(name, (x, y, 1000.0 + half[2]), 0.0, half)


def test_geometry_defects(robot):
    target = box("column", -600.0, 500.0, (25.0, 25.0, 75.0))
    clear = generate.Candidate(0, 0, "side", "full", target, (box("O1", -430.0, 330.0),))
    assert generate.geometry_defect(clear, robot) == ""
    near = generate.Candidate(0, 0, "side", "full", target, (box("O1", -600.0, 420.0),))
    assert generate.geometry_defect(near, robot) == generate.OVERLAP  # 80 mm < 25 + 56.6 + 10
    apart = (box("O1", -430.0, 330.0), box("O2", -430.0, 400.0))
    assert generate.geometry_defect(generate.Candidate(0, 0, "side", "full", target, apart), robot)
    far = box("column", -900.0, 500.0, (25.0, 25.0, 75.0))
    assert generate.geometry_defect(generate.Candidate(0, 0, "side", "full", far, ()), robot) == (
        generate.TOO_FAR
    )


def suite_files() -> list[Path]:
    return sorted(SUITE.glob("s*.toml"))


def test_the_committed_suite_loads_with_references():
    files = suite_files()
    assert [p.name for p in files] == [f"s{k:03d}.toml" for k in range(50)]
    kinds = set()
    for k, path in enumerate(files):
        scene, _ = resolve_scene(None, path, "a")  # validates the [reference] against every Pa row
        assert scene.name == f"S{k:03d}" and scene.reference is not None, path
        assert scene.robot.source == problems_dir() / "aros.toml"
        target = scene.target
        assert np.linalg.norm(np.subtract(target.position_mm, scene.robot.shoulder_mm)) <= (
            generate.COMFORT * scene.robot.reach_mm
        )
        bottom = target.position_mm[2] - target.half_size_mm[2]
        assert bottom in (generate.AROS.table_z_mm, generate.AROS.table_z_mm + generate.WHEEL_SUPPORT_MM), (
            path
        )
        assert len(scene.obstacles) <= 3
        end = bounce_posture_instance(scene, time_grid(0.1), scene.reference.theta_f_rad)
        assert ends_violated(end) == "", path  # θ0 and θf clear: Pb can hold in continuous time
        kinds.add((scene.grip_type, scene.closure))
        assert math.isclose(scene.target_clearance0_mm, 10.0)
        assert math.isclose(scene.obstacle_clearance_mm, 5.0)
    assert kinds == {("side", "full"), ("side", "precision"), ("above", "full"), ("above", "precision")}
    assert "--seed 0 --out problems/suite" in (SUITE / "README.md").read_text()


def test_the_suite_config_names_every_suite_scene_in_both_parts():
    config = load_config(REPO / "configs" / "suite.toml")
    named = {(spec.scene_file.resolve(), spec.part) for spec in config.problems if spec.scene_file}
    assert named == {(p.resolve(), part) for p in suite_files() for part in "ab"}
    assert config.dts == (0.05,) and config.grids == ("fixed", "adaptive")
    paper = load_config(REPO / "configs" / "paper.toml")
    assert config.solvers == paper.solvers and config.limits == paper.limits


def test_a_suite_scene_is_named_as_packaged_in_records(tmp_path):
    from aros_bench import problems_dir
    from aros_bench.problem.scene import load_scene, scene_file_label, scene_file_path

    path = problems_dir() / "suite" / "s000.toml"
    label = scene_file_label(path)
    assert label == "problems/suite/s000.toml"  # valid on any clone or install, as problems/P1.toml
    assert scene_file_path(label).resolve() == path.resolve()
    assert load_scene(path).shown == label
    outside = tmp_path / "s000.toml"
    outside.write_text(path.read_text())
    assert scene_file_label(outside) == str(outside.resolve())
