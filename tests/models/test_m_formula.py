"""M by formula per robot and scene (problems/README.md), against the rows the model builds:
S moving spheres, L limited joints, C coupling rows, n obstacles,
    M(Pa) = 4 + S·n + 2L,    M(Pb) = (N_T − 1)(2L + S(n + 1)) + C + 2L.
ARoS (S = 21, L = 10, C = 1) gives the paper's 24 + 21n and 21 + (N_T − 1)(20 + 21(n + 1))."""

import pytest

from aros_bench import problems_dir
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.pyomo_model import build_model
from aros_bench.models.rows import model_size

PAPER_M = {("P1", "a"): 45, ("P2", "a"): 66, ("P1", "b", 0.1): 579, ("P2", "b", 0.025): 3258}


def formula(robot, n_obs: int, part: str, n_steps: int | None = None) -> int:
    spheres = robot.n_spheres
    limited = robot.n_joints - (1 if robot.hand.kind == "barrett" else 0)  # a Barrett spread has none
    coupling = 1 if robot.hand.kind == "barrett" else 0
    if part == "a":
        return 4 + spheres * n_obs + 2 * limited
    assert n_steps is not None
    return (n_steps - 1) * (2 * limited + spheres * (n_obs + 1)) + coupling + 2 * limited


@pytest.mark.parametrize("scene", ["P1", "P2", "P3", "P4"])
@pytest.mark.parametrize(("part", "dt"), [("a", None), ("b", 0.1), ("b", 0.05)])
def test_panda_m_is_the_formula(scene, part, dt):
    loaded, _ = resolve_scene(None, problems_dir() / "panda" / f"{scene}.toml", part)
    instance = resolve_instance(loaded, part, dt)
    robot = loaded.robot
    assert (robot.n_spheres, robot.n_joints) == (32, 8)  # 40 imported, 8 that no joint moves
    expected = formula(robot, len(loaded.obstacles), part, instance.grid.n_steps if instance.grid else None)
    n_vars, m = model_size(instance)
    assert m == expected
    assert n_vars == (7 if part == "a" else 8)
    if part == "a" or dt == 0.1:
        assert expected == build_model(instance).M  # the Pyomo model's rows, counted


@pytest.mark.parametrize("key", list(PAPER_M))
def test_aros_formula_is_the_papers(key):
    scene, part, *dt = key
    loaded, _ = resolve_scene(scene + part, None, None)
    instance = resolve_instance(loaded, part, dt[0] if dt else None)
    steps = instance.grid.n_steps if instance.grid else None
    assert (
        formula(loaded.robot, len(loaded.obstacles), part, steps) == PAPER_M[key] == model_size(instance)[1]
    )
