"""`aros-bench robot import` and `robot list`: the committed Panda file is what the import writes,
byte for byte; the cylinder rule covers; bad input is one line and exit 2."""

import math

import numpy as np
import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench import problems_dir
from aros_bench.robot.robot_file import load_robot
from aros_bench.robot.urdf import cylinder_row

pytest.importorskip("yourdfpy")
PANDA = "example-robot-data/robots/panda_description/urdf/panda_collision.urdf"


def test_reimport_reproduces_the_committed_panda_file(tmp_path):
    committed = problems_dir() / "panda.toml"
    command = dict(load_robot(committed).provenance)["command"].split()
    assert command[:3] == ["aros-bench", "robot", "import"]
    ran = aros(*command[1:], "--out", tmp_path / "panda.toml")
    assert ran.code == 0, ran.output
    assert (tmp_path / "panda.toml").read_bytes() == committed.read_bytes()
    assert "7 arm joints + parallel hand" in ran.err


def test_panda_file_names_its_provenance():
    provenance = dict(load_robot(problems_dir() / "panda.toml").provenance)
    assert provenance["package"] == "example-robot-data"
    assert provenance["file"] == PANDA
    assert provenance["license"] == "BSD-3-Clause"
    assert provenance["file_license"].startswith("Apache License Version 2.0")
    assert len(provenance["file_sha256"]) == 64


@pytest.mark.parametrize(("radius", "length"), [(90.0, 283.0), (45.0, 10.0), (15.0, 30.0), (50.0, 150.0)])
def test_cylinder_row_covers_the_cylinder_and_is_never_smaller(radius, length):
    along, r = cylinder_row(radius, length)
    assert r >= radius and along[0] == -length / 2 and math.isclose(along[-1], length / 2)
    assert max(np.diff(along)) <= radius + 1e-12
    rng = np.random.default_rng(1)
    z = rng.uniform(-length / 2, length / 2, 5000)
    rho = np.full(5000, radius)  # the mantle: farthest from the axis
    gaps = np.sqrt(rho[:, None] ** 2 + (z[:, None] - np.array(along)[None]) ** 2) - r
    assert np.all(gaps.min(axis=1) <= 1e-9)


def test_barrett_hand_on_an_imported_chain(tmp_path):
    ran = aros(
        "robot", "import", PANDA, "--tool", "panda_link8", "--hand", "barrett", "--out", tmp_path / "b.toml"
    )
    assert ran.code == 0, ran.output
    robot = load_robot(tmp_path / "b.toml")
    assert (robot.n_joints, robot.hand.kind) == (11, "barrett")
    aros_robot = load_robot(problems_dir() / "aros.toml")
    assert robot.hand == aros_robot.hand and robot.finger_spheres == aros_robot.finger_spheres
    np.testing.assert_array_equal(robot.theta_min_rad[7:], aros_robot.theta_min_rad[7:])


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ((PANDA, "--tool", "no_such_link", "--hand", "parallel"), ("no link 'no_such_link'",)),
        (("no-such-package/robot.urdf", "--tool", "x", "--hand", "parallel"), ("nor a path inside",)),
        ((PANDA, "--tool", "panda_link7", "--hand", "parallel"), ("two prismatic finger joints",)),
    ],
)
def test_bad_import_is_one_line(tmp_path, args, words):
    assert_one_line_exit_2(aros("robot", "import", *args, "--out", tmp_path / "r.toml"), *words)


def test_robot_list_names_both_robots():
    ran = aros("robot", "list")
    assert ran.code == 0
    lines = ran.out.splitlines()
    assert [line.split()[0] for line in lines] == ["aros", "panda"]
    assert "example-robot-data 6.0.0" in lines[1] and "32 spheres (+8 that no joint moves)" in lines[1]
