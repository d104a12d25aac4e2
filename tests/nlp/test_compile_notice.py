"""The first compile of the engine for an object count says so, with an estimate, on stderr, also in
a sweep's parent; `cache warm --objects` (issue 22 item 7). No real compile: a fresh temporary
cache and a fake compiler (it copies the source, so the 'library' never loads and the run falls
back to SX after the line has been said)."""

from __future__ import annotations

import json
import sys

import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.cli.cache import object_counts, packaged_needs
from aros_bench.errors import UserError
from aros_bench.models.catalog import resolve_scene
from aros_bench.nlp import cache, compile_notice, engine

FAKE_CC = (
    "#!{python}\nimport sys, shutil\nif '--version' in sys.argv: print('fakecc 1.0'); sys.exit(0)\n"
    "shutil.copy(sys.argv[-1], sys.argv[sys.argv.index('-o') + 1])\n"
)


@pytest.fixture
def fake_cc(tmp_path, monkeypatch) -> dict[str, str]:
    """A fresh cache, a compiler that compiles nothing, and nothing said or loaded yet."""
    script = tmp_path / "fakecc"
    script.write_text(FAKE_CC.format(python=sys.executable))
    script.chmod(0o755)
    env = {"CC": str(script), cache.CACHE_ENV: str(tmp_path / "cache")}
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    monkeypatch.delenv(engine.ENGINE_ENV, raising=False)
    monkeypatch.setattr(engine, "_LOADED", {})
    monkeypatch.setattr(engine, "_WARNED", set())
    monkeypatch.setattr(compile_notice, "_said", set())
    monkeypatch.setattr(cache, "_IDENTITIES", {})
    return env


def test_a_first_compile_says_so_once(fake_cc, capsys):
    robot = resolve_scene("P1a", None, None)[0].robot
    for _ in range(2):
        with pytest.raises(cache.EngineUnavailable), pytest.warns(cache.CacheWarning):
            engine.compiled_point(robot, 1)
    err = capsys.readouterr().err
    want = f"compiling the engine for 1 object (once, about {compile_notice.measured_s(1):.0f} s)"
    assert err.count(want) == 1, err


def test_the_estimate_follows_this_machines_previous_compiles(fake_cc, tmp_path):
    assert compile_notice.estimate_s(4) == compile_notice.MEASURED_S[4]  # nothing recorded yet
    entry = tmp_path / "cache" / "aros_point_2-0123456789abcdef01234567"
    entry.mkdir(parents=True)
    slow = 3 * compile_notice.MEASURED_S[2]
    (entry / cache.MANIFEST).write_text(json.dumps({"shape": {"n_objects": 2}, "compile_s": slow}))
    assert compile_notice.estimate_s(4) == pytest.approx(3 * compile_notice.MEASURED_S[4])
    measured = compile_notice.MEASURED_S
    assert compile_notice.measured_s(6) == pytest.approx(measured[4] + 2 / 5 * (measured[9] - measured[4]))
    slope = (measured[17] - measured[1]) / 16
    assert compile_notice.measured_s(1001) == pytest.approx(measured[17] + 984 * slope)


def test_a_sweeps_parent_says_it(fake_cc, tmp_path):
    """The compile happens in bench's parent (nlp/prepared.py), before any worker is forked."""
    config = tmp_path / "one.toml"
    config.write_text(
        'problems = ["P1b"]\ndts = [0.1]\nsolvers = ["ipopt"]\nrepeats = 1\nstarts = 1\ntime_limit_s = 30\n'
    )
    # a real process: the fake compiler's environment, and the engine it leaves, stay out of this one
    done = aros("bench", "--config", config, "--out", tmp_path / "o", process=True, env=fake_cc)
    assert "compiling the engine for 2 objects (once, about" in done.err, done.err
    assert "SX virtual machine" in done.err  # the fake library never loads: the flat path ran
    assert done.err.index("compiling the engine") < done.err.index("[1/1]")  # before the solve


@pytest.mark.parametrize(
    ("text", "counts"),
    [("1-6", [1, 2, 3, 4, 5, 6]), ("2,4", [2, 4]), ("1-2, 4,2", [1, 2, 4]), ("3", [3])],
    ids=["1-6", "2,4", "1-2, 4,2", "3"],
)
def test_object_counts(text, counts):
    assert object_counts(text) == counts


@pytest.mark.parametrize(
    "text", ["", "a", "0", "3-1", "1-", "2-x", "1-1000"], ids=lambda text: text or "empty"
)
def test_bad_object_counts_are_refused(text):
    with pytest.raises(UserError, match="--objects"):
        object_counts(text)


def test_warm_by_default_covers_the_packaged_scenes_and_the_suite():
    assert sorted(count for _, count in packaged_needs()) == [1, 2, 3, 4]


@pytest.mark.filterwarnings("ignore::aros_bench.nlp.cache.CacheWarning")
def test_warm_takes_objects(fake_cc):
    done = aros("cache", "warm", "--objects", "1")
    assert done.code == 0, done.output
    assert "compiling the engine for 1 object (once" in done.output
    assert_one_line_exit_2(aros("cache", "warm", "--objects", "0-2"), "--objects")
