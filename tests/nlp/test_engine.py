"""The compiled engine (nlp/engine.py) against the flat SX translation of the Pyomo model, its disk
cache (nlp/cache.py) and the fallback when it cannot be had."""

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest
from support.cli import aros
from support.interruptible import children, finish, sigint_default, wait_for

from aros_bench.models.catalog import resolve_instance
from aros_bench.models.pyomo_model import build_model
from aros_bench.nlp import cache, engine
from aros_bench.nlp.compiled import compile_model
from aros_bench.nlp.engine import EngineWarning, compile_instance

HAVE_CC = any(shutil.which(name) for name in ("cc", "gcc"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler here: the engine cannot be built")
AGREE = 1e-12  # ‖Δ‖∞ ≤ AGREE · max(1, ‖ref‖∞)


@pytest.fixture(autouse=True)
def engine_not_forced(monkeypatch):
    """These tests choose the engine themselves, whatever the environment says."""
    monkeypatch.delenv(engine.ENGINE_ENV, raising=False)


def close(got, want) -> bool:
    got, want = np.asarray(got, dtype=float), np.asarray(want, dtype=float)
    return got.shape == want.shape and float(np.max(np.abs(got - want), initial=0.0)) <= AGREE * max(
        1.0, float(np.max(np.abs(want), initial=0.0))
    )


def both_paths(scenes, name, dt):
    problem = build_model(resolve_instance(scenes[name], "b", dt))
    return compile_instance(problem), compile_model(problem.model, problem.instance.name)


@needs_cc
@pytest.mark.parametrize("dt", [0.1, 0.05, 0.025])  # every packaged Pb, at the paper's three Δ
@pytest.mark.parametrize("name", ["P1", "P2", "P3", "P4"])
def test_engine_agrees_with_the_pyomo_translation(scenes, name, dt):
    fast, flat = both_paths(scenes, name, dt)
    assert (fast.engine, flat.engine) == ("c", "sx")
    assert (fast.n, fast.m, fast.M) == (flat.n, flat.m, flat.M)
    assert fast.row_names == flat.row_names and fast.var_names == flat.var_names
    for a, b in ((fast.lbx, flat.lbx), (fast.ubx, flat.ubx), (fast.lbg, flat.lbg), (fast.ubg, flat.ubg)):
        finite = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), finite) and close(a[finite], b[finite])
    np.testing.assert_array_equal(fast.x0, flat.x0)
    rng = np.random.default_rng(3)
    low, high = np.maximum(flat.lbx, -3.0), np.minimum(flat.ubx, 3.0)
    for _ in range(3):
        x = rng.uniform(low, high)
        lam, sigma = rng.normal(size=flat.m), float(rng.uniform(0.1, 2.0))
        assert close(fast.f(x), flat.f(x))
        assert close(fast.grad(x), flat.grad(x))
        assert close(fast.g(x), flat.g(x))
        assert close(fast.jac(x).toarray(), flat.jac(x).toarray())
        assert close(fast.hess(x, sigma, lam).toarray(), flat.hess(x, sigma, lam).toarray())


@needs_cc
def test_nonzeros_follow_the_declared_structure(scenes):
    fast, flat = both_paths(scenes, "P3", 0.1)
    x = flat.x0 + 0.1
    lam = np.linspace(-1.0, 1.0, flat.m)
    for nlp in (fast, flat):
        rows, cols = nlp.jac_structure
        np.testing.assert_array_equal(nlp.jac_values(x), nlp.jac(x).toarray()[rows, cols])
        np.testing.assert_array_equal(nlp.jac_dense(x), nlp.jac(x).toarray())
        rows, cols = nlp.hess_structure
        assert np.all(rows >= cols)  # lower triangle
        np.testing.assert_array_equal(
            nlp.hess_values(x, 1.0, lam), nlp.hess(x, 1.0, lam).toarray()[rows, cols]
        )


@needs_cc
def test_callbacks_are_timed_and_counted(scenes):
    fast, _ = both_paths(scenes, "P1", 0.1)
    fast.clock.reset()
    for _ in range(5):
        fast.jac_values(fast.x0)
    assert fast.clock.calls == 5 and fast.clock.cpu_s > 0


def test_engine_env_forces_the_flat_path(scenes, monkeypatch):
    monkeypatch.setenv(engine.ENGINE_ENV, "sx")
    problem = build_model(resolve_instance(scenes["P1"], "b", 0.1))
    assert compile_instance(problem).engine == "sx"


def test_pa_runs_on_the_flat_path(scenes):
    assert compile_instance(build_model(resolve_instance(scenes["P1"], "a", None))).engine == "sx"


@pytest.fixture
def fresh_engine(monkeypatch, tmp_path):
    """An empty cache folder and nothing loaded in this process."""
    monkeypatch.setattr(engine, "_LOADED", {})
    monkeypatch.setattr(engine, "_WARNED", set())
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache"


def fallback_warning(scenes) -> str:
    problem = build_model(resolve_instance(scenes["P1"], "b", 0.1))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        nlp = compile_instance(problem)
    assert nlp.engine == "sx"
    messages = [str(w.message) for w in caught if issubclass(w.category, EngineWarning)]
    assert len(messages) == 1 and "\n" not in messages[0]
    return messages[0]


def write_script(path: Path, body: str) -> Path:
    path.write_text(f"#!{sys.executable}\n{body}")
    path.chmod(0o755)
    return path


def test_no_compiler_falls_back_with_one_line(scenes, fresh_engine, monkeypatch):
    monkeypatch.setenv("PATH", "")
    monkeypatch.delenv("CC", raising=False)
    assert "no C compiler" in fallback_warning(scenes)
    assert not fresh_engine.exists() or not any(fresh_engine.iterdir())


@pytest.mark.parametrize("given", ["/nonexistent/bin/cc", "no-such-compiler-here", "not-executable"])
def test_an_invalid_cc_is_named_not_replaced(scenes, fresh_engine, monkeypatch, tmp_path, given):
    """$CC names nothing that runs: one line naming $CC and its value, even when cc is on PATH
    (issue 22 item 29), never a silent cc instead."""
    if given == "not-executable":
        given = str(tmp_path / "plain-file")
        Path(given).write_text("int main;\n")
    monkeypatch.setenv("CC", given)
    with pytest.raises(cache.EngineUnavailable) as caught:
        cache.compiler()
    assert f"$CC={given!r}" in str(caught.value) and "\n" not in str(caught.value)
    assert f"$CC={given!r}" in fallback_warning(scenes)


def test_compile_failure_falls_back_and_leaves_nothing(scenes, fresh_engine, monkeypatch, tmp_path):
    failing = write_script(
        tmp_path / "badcc",
        "import sys\nif '--version' in sys.argv: print('badcc 1.0'); sys.exit(0)\n"
        "sys.stderr.write('badcc: internal error\\n'); sys.exit(1)\n",
    )
    monkeypatch.setenv("CC", str(failing))
    assert "badcc: internal error" in fallback_warning(scenes)
    assert list(fresh_engine.iterdir()) == []  # the half-built entry was removed


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_cache_falls_back(scenes, fresh_engine):
    fresh_engine.mkdir()
    fresh_engine.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        assert "not writable" in fallback_warning(scenes)
    finally:
        fresh_engine.chmod(0o755)


def test_cache_under_a_file_falls_back(scenes, fresh_engine, monkeypatch, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv(cache.CACHE_ENV, str(blocker / "cache"))
    assert "not writable" in fallback_warning(scenes)


def fake_compiler(tmp_path: Path, pause_s: float = 0.0) -> Path:
    """Writes the source's bytes as the 'library' (enough for the cache's own logic)."""
    return write_script(
        tmp_path / "fakecc",
        "import sys, time, shutil\nif '--version' in sys.argv: print('fakecc 1.0'); sys.exit(0)\n"
        f"time.sleep({pause_s})\nout = sys.argv[sys.argv.index('-o') + 1]\nshutil.copy(sys.argv[-1], out)\n",
    )


def test_concurrent_builds_agree_on_one_entry(fresh_engine, monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path, pause_s=0.3)))
    found: list[Path] = []
    threads = [
        threading.Thread(target=lambda: found.append(cache.library("demo", "int x;"))) for _ in range(4)
    ]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(found) == 4 and len(set(found)) == 1
    assert [p.name for p in fresh_engine.iterdir()] == [found[0].parent.name]  # no build folder left
    assert found[0].read_text() == "int x;"


def test_an_interrupted_compile_leaves_no_compiler_running(fresh_engine, tmp_path):
    """Ctrl-C while the compiler runs (in a session of its own): it goes too, and so does its folder."""
    pid_file = tmp_path / "cc.pid"
    stuck = write_script(
        tmp_path / "stuckcc",
        "import os, sys, time\nif '--version' in sys.argv: print('stuckcc 1.0'); sys.exit(0)\n"
        f"open({str(pid_file)!r}, 'w').write(str(os.getpid()))\ntime.sleep(600)\n",
    )
    code = "from aros_bench.nlp import cache; cache.library('demo', 'int x;')"
    env = {**os.environ, "CC": str(stuck), cache.CACHE_ENV: str(fresh_engine)}
    proc = subprocess.Popen(
        [sys.executable, "-c", code], env=env, stderr=subprocess.PIPE, text=True, preexec_fn=sigint_default
    )
    compiler = wait_for(
        "the compiler to write its pid", lambda: pid_file.is_file() and pid_file.read_text(), proc
    )
    running = [p for p in children(proc.pid) if p.pid == int(compiler)]
    assert running, "the compiler is not the child of the process that started it"
    proc.send_signal(signal.SIGINT)
    err = finish(proc, "the interrupted process to exit")
    assert "KeyboardInterrupt" in err
    assert not running[0].alive, "the compiler outlived the process it compiled for"
    assert list(fresh_engine.iterdir()) == []  # its build folder went with it


def test_a_changed_source_makes_a_new_entry(fresh_engine, monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path)))
    assert cache.library("demo", "int x;") != cache.library("demo", "int y;")
    assert len(cache.info().entries) == 2


def test_a_corrupt_entry_is_never_used(fresh_engine, monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path)))
    library = cache.library("demo", "int x;")
    library.write_text("garbage")  # the manifest's hash no longer matches
    assert cache.library("demo", "int x;").read_text() == "int x;"  # rebuilt
    manifest = json.loads((library.parent / cache.MANIFEST).read_text())
    assert manifest["library_sha256"] != ""


def test_cache_info_and_clear(fresh_engine, monkeypatch, tmp_path):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path)))
    cache.library("demo", "int x;")
    shown = aros("cache", "info")
    assert shown.code == 0 and str(fresh_engine) in shown.output and "demo-" in shown.output
    cleared = aros("cache", "clear")
    assert cleared.code == 0 and "1 entry" in cleared.output
    assert cache.info().entries == []


@needs_cc
def test_a_cached_engine_loads_without_rebuilding_its_functions(scenes, monkeypatch):
    engine.compiled_point(scenes["P4"].robot, len(scenes["P4"].obstacles) + 1)  # in the cache now
    monkeypatch.setattr(engine, "_LOADED", {})

    def refuse(*args):
        raise AssertionError("the functions were rebuilt although the cache holds them")

    monkeypatch.setattr(engine, "point_functions", refuse)
    problem = build_model(resolve_instance(scenes["P4"], "b", 0.1))
    assert engine.engine_nlp(problem).engine == "c"
