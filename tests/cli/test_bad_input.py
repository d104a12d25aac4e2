"""Bad input on every command: one line on stderr, exit status 2, nothing written."""

from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2
from support.paths import REPO

NOWHERE = "/nonexistent/aros-bench-test"


def write_inputs(tmp):
    from aros_bench import problems_dir

    p1 = (problems_dir() / "P1.toml").read_text().split("[reference]")[0]
    (tmp / "huge.toml").write_text(p1.replace("1060.0]", "1" + "0" * 400 + "]", 1))
    (tmp / "same.toml").write_text(
        f'problems = ["P1a", "{problems_dir() / "P1.toml"}:a"]\nsolvers = ["ipopt"]\n'
    )
    (tmp / "forever.toml").write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\ntime_limit_s = 1e308\n')
    (tmp / "bad.toml").write_text('problems = ["P1a"]\nsolvers = ["nosuch"]\n')
    (tmp / "scene.toml").write_text(
        'name = "S"\n[target]\nposition = [nan, 0.0, 0.0]\n'
        'half_size = [1.0, 1.0, 1.0]\n[grip]\ntype = "side"\nclosure = "full"\n'
    )


def cases(tmp):
    bad_config = tmp / "bad.toml"
    bad_scene = tmp / "scene.toml"
    out = str(tmp / "out")
    return [
        ["run", "--problem", "P1x", "--out", out],
        ["run", "--problem", "P1a", "--solver", "nosuch", "--out", out],
        ["run", "--problem", "P1a", "--option", "ipopt.max_iter", "--out", out],
        ["run", "--problem", "P1a", "--option", "ipopt.bogus=3", "--out", out],
        ["run", "--problem", "P1b", "--dt", "-0.1", "--out", out],
        ["run", "--problem", "P1b", "--dt", "0.03", "--out", out],
        ["run", "--scene", str(bad_scene), "--part", "a", "--out", out],
        ["run", "--scene", str(tmp / "missing.toml"), "--part", "a", "--out", out],
        ["run", "--scene", str(bad_scene), "--out", out],
        ["run", "--problem", "P1a", "--time-limit", "0", "--out", out],
        ["bench", "--config", str(bad_config), "--out", out],
        ["bench", "--out", out],  # no --config: click 8.5 let a required Path option through as None
        ["bench", "--config", str(tmp / "missing.toml"), "--out", out],
        ["bench", "--config", "configs/ci.toml", "--resume", "--out", out],
        ["bench", "--config", "configs/ci.toml", "-j", "0", "--out", out],
        ["table", NOWHERE],
        ["table", str(tmp)],
        ["verify", NOWHERE],
        ["report", NOWHERE],
        ["plot", "--problem", "P1b", "--dt", "0.1", "--run", NOWHERE, "--out", out],
        ["plot", "--problem", "P1a", "--out", out],
        ["regress", "--baseline", str(tmp / "missing.csv"), "--out", out],
        ["export", "--problem", "P1b", "--format", "nl", "--out", str(tmp / "x.nl")],
        ["export", "--problem", "P1a", "--format", "lp", "--out", str(tmp / "x.lp")],
        ["list", "things"],
        ["run", "--problem", "P1a", "--option", "ipopt.max_iter=abc", "--out", out],
        ["run", "--problem", "P1a", "--out", "/proc/aros-bench-cannot-write"],
        ["bench", "--config", "configs/ci.toml", "--out", "/proc/aros-bench-cannot-write"],
        ["export", "--problem", "P1a", "--format", "nl", "--out", "/proc/x.nl"],
        ["nosuchcommand"],
        ["docs", "nosuchtopic"],
        ["reference", str(tmp / "missing.toml")],
        ["reference", str(bad_scene)],
        ["verify-point", "--problem", "P1a", "--x", str(tmp / "missing.txt")],
        ["verify-point", "--problem", "P1a", "--x", str(bad_config)],
        ["bench", "--config", "configs/ci.toml", "--resume", "--force", "--out", out],
        ["run", "--problem", "P1a", "--starts", "1000000", "--out", out],
        ["run", "--problem", "P1a", "-j", "0", "--out", out],
        ["table", NOWHERE, "--format", "latex"],
        ["run", "--problem", "P1b", "--dt", "1e-320", "--out", out],
        ["run", "--problem", "P1a", "--time-limit", "1e308", "--out", out],
        ["run", "--scene", str(tmp / "huge.toml"), "--part", "a", "--out", out],
        ["bench", "--config", str(tmp / "same.toml"), "--out", out],
        ["bench", "--config", str(tmp / "forever.toml"), "--out", out],
        ["export", "--problem", "P1a", "--out", str(tmp / "x.nl")],  # click lists the choices on lines
        ["table"],
        ["table", str(REPO / "results" / "paper"), NOWHERE, "--table", "robots"],
        ["table", str(REPO / "results" / "paper"), "--table", "robots"],  # one robot: nothing beside it
        ["table", str(REPO / "results" / "paper"), str(REPO / "results" / "paper" / ".")],
    ]


NAMED = cases(Path("TMP"))  # each case by its command line ("--out TMP/out" left out)
NAMES = [" ".join(args).replace(" --out TMP/out", "") for args in NAMED]


@pytest.mark.parametrize("index", range(len(NAMED)), ids=NAMES)
def test_bad_input(tmp_path, index):
    write_inputs(tmp_path)
    args = cases(tmp_path)[index]
    before = set(tmp_path.rglob("*"))
    assert_one_line_exit_2(aros(*args))
    assert set(tmp_path.rglob("*")) == before, args
