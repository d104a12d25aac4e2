import dataclasses
import math
from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.scenes import p1_text

from aros_bench import problems_dir
from aros_bench.errors import UserError
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.problem.motion import time_grid
from aros_bench.problem.scene import load_scene

MINIMAL = """
name = "S"
[target]
position = [-600.0, 500.0, 1075.0]
half_size = [25.0, 25.0, 75.0]
[grip]
type = "side"
closure = "full"
"""


def write(tmp_path: Path, text: str, name: str = "scene.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_defaults_of_a_minimal_scene(tmp_path):
    scene = load_scene(write(tmp_path, MINIMAL))
    assert scene.description == ""
    assert scene.target.name == "target"
    assert scene.target.rpy_rad == (0.0, 0.0, 0.0)
    assert scene.obstacle_clearance_mm == 5.0
    assert scene.target_clearance0_mm == 10.0
    assert scene.obstacles == ()
    assert scene.reference is None
    assert scene.robot.name == "aros"


def test_obstacle_names_default_to_o1_o2(tmp_path):
    text = MINIMAL + "[[obstacles]]\nposition = [0.0, 0.0, 0.0]\nhalf_size = [1.0, 1.0, 1.0]\n" * 2
    scene = load_scene(write(tmp_path, text))
    assert [o.name for o in scene.obstacles] == ["O1", "O2"]


def test_packaged_scenes_match_model_md(scenes):
    p2 = scenes["P2"]
    assert p2.target.position_mm == (-600.0, 500.0, 1075.0)
    assert [o.position_mm for o in p2.obstacles] == [(-430.0, 330.0, 1060.0), (-640.0, 380.0, 1060.0)]
    p4 = scenes["P4"]
    assert (p4.grip_type, p4.closure) == ("above", "precision")
    assert p4.target.half_size_mm == (45.0, 45.0, 12.0)
    assert [o.position_mm for o in p4.obstacles] == [(-420.0, 300.0, 1060.0), (-600.0, 560.0, 1060.0)]


BAD = [
    ("missing key", MINIMAL.replace('type = "side"\n', ""), "grip.type: missing"),
    ("wrong type", MINIMAL.replace("[-600.0, 500.0, 1075.0]", '"here"'), "target.position: expected a list"),
    ("short list", MINIMAL.replace("[-600.0, 500.0, 1075.0]", "[1.0, 2.0]"), "target.position"),
    ("nan", MINIMAL.replace("[-600.0, 500.0, 1075.0]", "[nan, 500.0, 1075.0]"), "finite"),
    ("zero size", MINIMAL.replace("[25.0, 25.0, 75.0]", "[0.0, 25.0, 75.0]"), "target.half_size[0]"),
    ("negative size", MINIMAL.replace("[25.0, 25.0, 75.0]", "[25.0, -1.0, 75.0]"), "positive"),
    ("grip word", MINIMAL.replace('"side"', '"sideways"'), "grip.type: must be one of side, above"),
    ("closure word", MINIMAL.replace('"full"', '"loose"'), "grip.closure"),
    ("unknown key", MINIMAL + "colour = 3\n", "colour: unknown key"),
    ("name with a slash", MINIMAL.replace('name = "S"', 'name = "my/scene"'), "name: must be letters"),
    (
        "typo in table",
        MINIMAL.replace("half_size", "rpyy = [0.0, 0.0, 0.0]\nhalf_size"),
        "target.rpyy: unknown key",
    ),
    ("unreachable", MINIMAL.replace("[-600.0, 500.0, 1075.0]", "[-1600.0, 500.0, 1075.0]"), "out of reach"),
    ("bool number", MINIMAL.replace("[-600.0, 500.0, 1075.0]", "[true, 500.0, 1075.0]"), "expected a number"),
    ("not toml", "name = ", "not valid TOML"),
    ("unknown robot", 'robot = "nobody"\n' + MINIMAL, "robot: no file nobody.toml"),
    ("too big for the hand", MINIMAL.replace("[25.0, 25.0, 75.0]", "[130.0, 130.0, 75.0]"), "does not fit"),
    ("negative clearance", MINIMAL + "[clearance]\nobstacle_mm = -1.0\n", "clearance.obstacle_mm"),
    (
        "duplicate names",
        MINIMAL + '[[obstacles]]\nname = "target"\nposition = [0.0, 0.0, 0.0]\nhalf_size = [1.0, 1.0, 1.0]\n',
        "distinct",
    ),
]


@pytest.mark.parametrize(("label", "text", "message"), BAD, ids=[b[0] for b in BAD])
def test_bad_scene_is_one_line_user_error(tmp_path, label, text, message):
    path = write(tmp_path, text)
    with pytest.raises(UserError) as caught:
        scene, part = resolve_scene(None, path, "a")
        resolve_instance(scene, part, None)
    text = str(caught.value)
    assert message in text
    assert str(path) in text
    assert "\n" not in text


def test_cli_bad_scene_exit_2_one_line_no_traceback(tmp_path):
    """In a real interpreter: `python -m aros_bench` exits with the status main() returns."""
    path = write(tmp_path, MINIMAL.replace('"side"', '"sideways"'))
    out = tmp_path / "x.nl"
    ran = aros("export", "--scene", path, "--part", "a", "--format", "nl", "--out", out, process=True)
    assert_one_line_exit_2(ran, "grip.type")
    assert not out.exists()


def test_missing_scene_file(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        resolve_scene(None, tmp_path / "none.toml", "a")


@pytest.mark.parametrize("dt", [0.0, -0.1, 0.3, 0.7, 1.0, 1e-4, math.nan, math.inf])
def test_bad_dt(dt):
    with pytest.raises(UserError):
        time_grid(dt)


@pytest.mark.parametrize(("dt", "n"), [(0.1, 10), (0.05, 20), (0.025, 40), (0.5, 2), (0.0005, 2000)])
def test_good_dt(dt, n):
    assert time_grid(dt).n_steps == n


def test_dt_with_pa_and_pb_without_dt(scenes):
    with pytest.raises(UserError, match="Pb problems only"):
        resolve_instance(scenes["P1"], "a", 0.1)
    with pytest.raises(UserError, match="needs --dt"):
        resolve_instance(scenes["P1"], "b", None)


def test_robot_file_beside_scene_wins(tmp_path):
    robot_text = (problems_dir() / "aros.toml").read_text().replace('name = "aros"', 'name = "mine"')
    write(tmp_path, robot_text, "mine.toml")
    scene = load_scene(write(tmp_path, 'robot = "mine"\n' + MINIMAL))
    assert scene.robot.name == "mine"


def test_bad_robot_file_names_file_and_key(tmp_path):
    robot_text = (problems_dir() / "aros.toml").read_text().replace("D3_mm = 9.5", "D3_mm = -9.5")
    write(tmp_path, robot_text, "bent.toml")
    with pytest.raises(UserError, match=r"bent.toml: hand.D3_mm"):
        load_scene(write(tmp_path, 'robot = "bent"\n' + MINIMAL))


@pytest.mark.parametrize("problem", ["P5a", "P1c", "p1a", "", "aros"])
def test_unknown_problem(problem):
    with pytest.raises(UserError, match="unknown problem"):
        resolve_scene(problem, None, None)


@pytest.mark.parametrize(
    ("scene_name", "part", "shown"),
    [("mine", "a", "mine_a"), ("mine", "b", "mine_b"), ("scene2", "a", "scene2a"), ("P3", "b", "P3b")],
)
def test_a_scene_name_and_its_part_stay_apart(tmp_path, scene_name, part, shown):
    """A name ending in a letter gets "_" before the part; after a digit it glues, as in P1a."""
    path = write(tmp_path, MINIMAL.replace('name = "S"', f'name = "{scene_name}"'))
    scene, _ = resolve_scene(None, path, "a")
    instance = dataclasses.replace(resolve_instance(scene, "a", None), part=part)
    assert instance.name == shown


def test_an_exported_scene_file_is_named_with_the_separator(tmp_path, monkeypatch):
    path = write(tmp_path, MINIMAL.replace('name = "S"', 'name = "mine"'))
    monkeypatch.chdir(tmp_path)
    result = aros("export", "--scene", path, "--part", "a", "--format", "nl")
    assert result.code == 0, result.output
    assert (tmp_path / "mine_a.nl").is_file() and not (tmp_path / "minea.nl").exists()


def test_scene_values_must_be_in_a_sane_range(tmp_path):
    scene = tmp_path / "far.toml"
    scene.write_text(p1_text("[1e308, 330.0, 1060.0]"))
    assert_one_line_exit_2(aros("run", "--scene", scene, "--part", "a"), "obstacles[0].position[0]", "10000")


def test_an_obstacle_on_the_target_is_warned_about(tmp_path):
    scene = tmp_path / "on.toml"
    scene.write_text(p1_text("[-600.0, 500.0, 1075.0]"))  # the column's own centre
    err = aros("export", "--scene", scene, "--part", "a", "--format", "nl", "--out", tmp_path / "a.nl").err
    assert "aros-bench: warning: " in err and "obstacle O1 overlaps the target column" in err


def test_coordinates_in_metres_are_warned_about(tmp_path):
    scene = tmp_path / "m.toml"
    text = p1_text().replace("[-600.0, 500.0, 1075.0]", "[-0.6, 0.5, 1.075]")
    text = text.replace("[25.0, 25.0, 75.0]", "[0.025, 0.025, 0.075]").replace(
        "[40.0, 40.0, 60.0]", "[0.04, 0.04, 0.06]"
    )
    scene.write_text(text.replace("[-430.0, 330.0, 1060.0]", "[-0.43, 0.33, 1.06]"))
    args = ["export", "--scene", str(scene), "--part", "a", "--format", "nl", "--out", str(tmp_path / "m.nl")]
    assert_one_line_exit_2(aros(*args), "out of reach", "look like metres")


def test_messages_name_a_scene_file_as_it_was_given(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("s.toml").write_text(p1_text().replace("[25.0, 25.0, 75.0]", "[250.0, 250.0, 75.0]"))
    err = assert_one_line_exit_2(aros("run", "--scene", "s.toml", "--part", "a"), "does not fit the hand")
    assert err.startswith("aros-bench: error: s.toml: target.half_size") and str(tmp_path) not in err
