"""The compiled-engine cache opens no library it should not (issue 22, items 16, 21, 24 and 28).

Opening a library runs its constructors, so a planted `engine.so` here writes a marker file when it
is opened, and every refusal asserts that the marker was not written. The cache folder, the entry and
its files must be the user's own and not writable by others; an entry must be named by the key of
its own source and compiler, and hold regular files only. A wrong entry is removed in one line and
rebuilt; a warmed cache serves without a compiler."""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from support.cli import Ran, aros, assert_one_line_exit_2

from aros_bench.cli import app
from aros_bench.models.catalog import resolve_instance, resolve_scene
from aros_bench.models.pyomo_model import build_model
from aros_bench.nlp import cache, compile_notice, engine
from aros_bench.nlp.cache import CacheWarning
from aros_bench.nlp.engine import EngineWarning, compile_instance

HAVE_CC = any(shutil.which(name) for name in ("cc", "gcc"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler here: no library can be built")
OTHER_UID = 54321
P1_OBJECTS = 2  # P1b: one obstacle and the target


@pytest.fixture(autouse=True)
def fresh(monkeypatch, tmp_path) -> Path:
    """An empty cache folder of this test's own, nothing loaded or said yet in this process."""
    monkeypatch.delenv(engine.ENGINE_ENV, raising=False)
    monkeypatch.setattr(engine, "_LOADED", {})
    monkeypatch.setattr(engine, "_WARNED", set())
    monkeypatch.setattr(app, "_warned", set())
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "cache"))
    return tmp_path / "cache"


@contextlib.contextmanager
def deadline(seconds: int):
    """Fail, rather than hang, when something blocks (an open() of a FIFO waits for a writer)."""

    def expire(signum, frame):
        raise TimeoutError(f"still blocked after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def recorded(call):
    """(result, messages of CacheWarning, messages of EngineWarning)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = call()
    said = [(w.category, str(w.message)) for w in caught]
    assert all("\n" not in message for _, message in said)
    return (
        result,
        [m for c, m in said if issubclass(c, CacheWarning)],
        [m for c, m in said if issubclass(c, EngineWarning)],
    )


def run_cli(*args: str) -> Ran:
    """The command run with every warning shown as it would be the first; never a traceback."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        ran = aros(*args)
    assert "Traceback" not in ran.err
    return ran


def p1b():
    scene, _ = resolve_scene("P1b", None, None)
    return build_model(resolve_instance(scene, "b", 0.1))


def p1b_recipe() -> str:
    return engine.recipe(resolve_scene("P1b", None, None)[0].robot, P1_OBJECTS)


def no_compiler(monkeypatch, tmp_path: Path) -> None:
    """How cache.compiler() looks: $CC, then cc and gcc on PATH; here none of them is found."""
    empty = tmp_path / "no-compilers-here"
    empty.mkdir(exist_ok=True)
    monkeypatch.setenv("CC", str(tmp_path / "nonexistent" / "cc"))
    monkeypatch.setenv("PATH", str(empty))
    with pytest.raises(cache.EngineUnavailable, match="no C compiler"):
        cache.compiler()


def fake_compiler(tmp_path: Path, version: str = "fakecc 1.0") -> Path:
    """Writes the source's bytes as the 'library': enough for the cache's own logic."""
    path = tmp_path / f"fakecc-{version.replace(' ', '-')}"
    path.write_text(
        f"#!{sys.executable}\nimport sys, shutil\n"
        f"if '--version' in sys.argv: print({version!r}); sys.exit(0)\n"
        "shutil.copy(sys.argv[-1], sys.argv[sys.argv.index('-o') + 1])\n"
    )
    path.chmod(0o755)
    return path


# --- a planted library ---------------------------------------------------------------------------


@pytest.fixture
def planted(tmp_path) -> tuple[bytes, Path]:
    """(a library whose constructor writes the marker file, the marker's path)."""
    if not HAVE_CC:
        pytest.skip("no C compiler here: the planted library cannot be built")
    marker = tmp_path / "the-planted-library-ran"
    source = tmp_path / "planted.c"
    source.write_text(
        "#include <stdio.h>\n"
        "__attribute__((constructor)) static void planted(void) {\n"
        f'    FILE *f = fopen("{marker}", "w"); if (f) {{ fputs("ran\\n", f); fclose(f); }}\n'
        "}\n"
    )
    library = tmp_path / "planted.so"
    subprocess.run([cache.compiler(), "-shared", "-fPIC", "-o", str(library), str(source)], check=True)
    # the marker does mean that it was opened
    subprocess.run(
        [sys.executable, "-c", "import ctypes, sys; ctypes.CDLL(sys.argv[1])", library], check=True
    )
    assert marker.exists()
    marker.unlink()
    return library.read_bytes(), marker


def plant(root: Path, library: bytes, folder: str | None = None) -> Path:
    """An entry for P1b's engine as someone who can write `root` would make it: named by the key of
    its source and the compiler here (unless `folder` is given), its manifest naming P1b's recipe,
    and the hash of its library."""
    root.mkdir(mode=0o700, parents=True, exist_ok=True)
    source = "/* planted */\n"
    identity = cache.compiler_identity()
    name = f"aros_point_{P1_OBJECTS}"
    entry = root / (folder or cache.entry_name(name, source, identity))
    entry.mkdir(mode=0o700)
    (entry / cache.SOURCE).write_text(source)
    (entry / cache.LIBRARY).write_bytes(library)
    manifest = {
        "library_sha256": hashlib.sha256(library).hexdigest(),
        "compiler_identity": identity,
        "recipes": [p1b_recipe()],
    }
    (entry / cache.MANIFEST).write_text(json.dumps(manifest))
    for item in entry.iterdir():
        item.chmod(0o600)
    return entry


def p1b_lookup():
    return cache.lookup(f"aros_point_{P1_OBJECTS}", p1b_recipe())


@pytest.mark.parametrize("compiler_here", [True, False], ids=["compiler", "no-compiler"])
def test_a_planted_library_in_a_folder_not_named_by_its_key_is_removed_unopened(
    planted, fresh, monkeypatch, tmp_path, compiler_here
):
    library, marker = planted
    entry = plant(fresh, library, folder=f"aros_point_{P1_OBJECTS}-{'0' * cache.KEY_LENGTH}")
    if compiler_here:
        found, removed, _ = recorded(p1b_lookup)
        assert found is None
    else:  # the whole way a Pb takes, with nothing to compile a genuine engine
        no_compiler(monkeypatch, tmp_path)
        nlp, removed, fallback = recorded(lambda: compile_instance(p1b()))
        assert nlp.engine == "sx" and len(fallback) == 1 and "no C compiler" in fallback[0]
    assert not marker.exists() and not entry.exists()
    assert len(removed) == 1 and "not named by the key" in removed[0] and "not loaded" in removed[0]


UNSAFE_ROOTS = {
    "group-writable": (lambda root: root.chmod(0o770), "writable by group or others"),
    "world-writable": (lambda root: root.chmod(0o1777), "writable by group or others"),
    "another user's": (lambda root: os.chown(root, OTHER_UID, -1), f"owned by uid {OTHER_UID}"),
}


@pytest.mark.parametrize("compiler_here", [True, False], ids=["compiler", "no-compiler"])
@pytest.mark.parametrize("how", list(UNSAFE_ROOTS))
def test_a_cache_folder_others_could_write_is_never_used(
    planted, fresh, monkeypatch, tmp_path, how, compiler_here
):
    if how == "another user's" and os.geteuid() != 0:
        pytest.skip("giving a folder to another user needs root")
    library, marker = planted
    entry = plant(fresh, library)  # would pass every check of the entry itself
    make_unsafe, says = UNSAFE_ROOTS[how]
    make_unsafe(fresh)
    if not compiler_here:
        no_compiler(monkeypatch, tmp_path)
    nlp, removed, fallback = recorded(lambda: compile_instance(p1b()))
    assert nlp.engine == "sx" and not marker.exists()
    assert removed == [] and entry.exists()  # not ours to touch
    assert len(fallback) == 1 and says in fallback[0] and "none of its libraries is loaded" in fallback[0]
    line = assert_one_line_exit_2(run_cli("cache", "warm"), says)  # asked for explicitly: an error
    assert line.startswith("aros-bench: error: the engine cache") and not marker.exists()
    # only the folder's permissions stood in the way: made safe, the same entry would be taken
    fresh.chmod(0o700)
    os.chown(fresh, os.geteuid(), -1)
    found = p1b_lookup()
    assert found is not None and found[0] == entry / cache.LIBRARY
    assert not marker.exists()  # lookup itself opens nothing


UNSAFE_ENTRIES = {
    "group-writable folder": lambda entry: entry.chmod(0o770),
    "world-writable library": lambda entry: (entry / cache.LIBRARY).chmod(0o666),
    "group-writable manifest": lambda entry: (entry / cache.MANIFEST).chmod(0o620),
    "another user's folder": lambda entry: os.chown(entry, OTHER_UID, -1),
    "another user's library": lambda entry: os.chown(entry / cache.LIBRARY, OTHER_UID, -1),
}


@pytest.mark.parametrize("how", list(UNSAFE_ENTRIES))
def test_an_entry_others_could_write_is_removed_unopened(planted, fresh, how):
    if "another user's" in how and os.geteuid() != 0:
        pytest.skip("giving a file to another user needs root")
    library, marker = planted
    entry = plant(fresh, library)
    UNSAFE_ENTRIES[how](entry)
    found, removed, _ = recorded(p1b_lookup)
    assert found is None and not marker.exists() and not entry.exists()
    assert len(removed) == 1 and str(entry) in removed[0]
    assert ("owned by uid" if "another user's" in how else "writable by group or others") in removed[0]


# --- odd files -----------------------------------------------------------------------------------


def findable_entry(tmp_path: Path, monkeypatch) -> Path:
    """A genuine entry (fake compiler), findable by the recipe "r"."""
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path)))
    library = cache.library("demo", "int x;")
    cache.annotate(library, "r", {})
    assert cache.lookup("demo", "r") == (library, json.loads((library.parent / cache.MANIFEST).read_text()))
    return library.parent


def fifo(path: Path) -> None:
    path.unlink()
    os.mkfifo(path)


def link_to_dev_zero(path: Path) -> None:
    path.unlink()
    path.symlink_to("/dev/zero")


@pytest.mark.parametrize("file", [cache.LIBRARY, cache.SOURCE, cache.MANIFEST])
@pytest.mark.parametrize(
    "make, says",
    [(fifo, "not a regular file"), (link_to_dev_zero, "symbolic link")],
    ids=["fifo", "dev-zero"],
)
def test_an_odd_file_in_an_entry_is_refused_without_reading_it(tmp_path, monkeypatch, file, make, says):
    entry = findable_entry(tmp_path, monkeypatch)
    make(entry / file)
    with deadline(20):
        found, removed, _ = recorded(lambda: cache.lookup("demo", "r"))
    assert found is None and not entry.exists()
    assert len(removed) == 1 and f"{file} is" in removed[0] and says in removed[0]
    make_again = findable_entry(tmp_path, monkeypatch)  # and the build path rebuilds it
    make(make_again / file)
    with deadline(20):
        rebuilt, removed, _ = recorded(lambda: cache.library("demo", "int x;"))
    assert len(removed) == 1 and rebuilt.read_text() == "int x;" and rebuilt.is_file()


def test_an_entry_that_is_a_symlink_is_refused(tmp_path, monkeypatch, fresh):
    entry = findable_entry(tmp_path, monkeypatch)
    elsewhere = tmp_path / "elsewhere"
    entry.rename(elsewhere)
    entry.symlink_to(elsewhere)
    found, removed, _ = recorded(lambda: cache.lookup("demo", "r"))
    assert found is None and len(removed) == 1 and "not a folder" in removed[0]
    assert not entry.is_symlink() and (elsewhere / cache.LIBRARY).exists()  # the link went, not its target


# --- a wrong entry is removed in one line and rebuilt ---------------------------------------------


def test_a_copied_entry_is_removed_in_one_line_and_rebuilt(tmp_path, monkeypatch, fresh):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path)))
    x, y = cache.library("demo", "int x;").parent, cache.library("demo", "int y;").parent
    shutil.rmtree(x)
    shutil.copytree(y, x)  # y's entry under x's name
    rebuilt, removed, _ = recorded(lambda: cache.library("demo", "int x;"))
    assert rebuilt == x / cache.LIBRARY and rebuilt.read_text() == "int x;"
    assert len(removed) == 1 and "not named by the key" in removed[0]


def test_an_entry_of_another_compiler_is_left_alone_and_serves_without_one(tmp_path, monkeypatch, fresh):
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path, "fakecc 1.0")))
    library = cache.library("demo", "int x;")
    cache.annotate(library, "r", {})
    monkeypatch.setenv("CC", str(fake_compiler(tmp_path, "fakecc 2.0")))
    found, removed, _ = recorded(lambda: cache.lookup("demo", "r"))
    assert found is None and removed == [] and library.exists()
    no_compiler(monkeypatch, tmp_path)  # the manifest's compiler, then
    found, removed, _ = recorded(lambda: cache.lookup("demo", "r"))
    assert found is not None and found[0] == library and removed == []


# --- the real engine: a warmed cache --------------------------------------------------------------


@pytest.fixture(scope="module")
def warmed(tmp_path_factory) -> Path:
    """A cache warmed by `aros-bench cache warm` from nothing (as `make setup` does on a fresh
    machine) under a umask that would leave group-writable files."""
    if not HAVE_CC:
        pytest.skip("no C compiler here: the engine cannot be built")
    root = tmp_path_factory.mktemp("warmed") / "cache"
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(cache.CACHE_ENV, str(root))
        patch.delenv(engine.ENGINE_ENV, raising=False)
        patch.setattr(engine, "_LOADED", {})
        previous = os.umask(0o002)
        try:
            assert aros("cache", "warm", "--objects", "2-3").code == 0  # P1–P4's
        finally:
            os.umask(previous)
    names = sorted(p.name.rpartition("-")[0] for p in root.iterdir())
    assert names == ["aros_point_2", "aros_point_3"]
    for path in [root, *root.rglob("*")]:
        assert not path.stat().st_mode & 0o022, path
    return root


def warmed_copy(warmed: Path, fresh: Path) -> dict[int, Path]:
    """This test's own copy of the warmed cache: {object count: entry}."""
    shutil.copytree(warmed, fresh)
    return {int(p.name.rpartition("-")[0].rpartition("_")[2]): p for p in fresh.iterdir()}


def test_a_warmed_cache_serves_without_a_compiler(warmed, fresh, monkeypatch, tmp_path):
    warmed_copy(warmed, fresh)
    no_compiler(monkeypatch, tmp_path)
    nlp, removed, fallback = recorded(lambda: compile_instance(p1b()))
    assert nlp.engine == "c" and removed == [] and fallback == []
    warm = run_cli("cache", "warm", "--objects", "2-3")
    assert warm.code == 0 and "compiled engine ready for 2 and 3 objects" in warm.out and warm.err == ""


def test_the_3_object_entry_in_the_2_object_folder_is_removed_and_rebuilt(warmed, fresh, monkeypatch):
    entries = warmed_copy(warmed, fresh)
    shutil.rmtree(entries[2])
    shutil.copytree(entries[3], entries[2])
    monkeypatch.setattr(compile_notice, "_said", set())  # a new process, as the command would be
    warm = run_cli("cache", "warm", "--objects", "2-3")
    err = warm.err
    assert warm.code == 0 and "compiled engine ready" in warm.out
    assert err.count("\n") == 2 and "not named by the key" in err and str(entries[2]) in err
    assert "compiling the engine for 2 objects (once, about" in err  # then rebuilt
    monkeypatch.setattr(engine, "_LOADED", {})
    nlp, removed, fallback = recorded(lambda: compile_instance(p1b()))  # the rebuilt one, found
    assert nlp.engine == "c" and removed == [] and fallback == []


@pytest.mark.parametrize("forged", [("recipes",), ("recipes", "shape", "probes")], ids=["recipe", "all"])
def test_a_forged_manifest_fails_the_self_check_of_the_fast_path(
    warmed, fresh, monkeypatch, tmp_path, forged
):
    """The 3-object entry renamed into the 2-object entries (its key kept) and told to answer
    P1b's recipe, with the 2-object entry's shape and probes: consistent as far as the cache can
    tell, so the fast path finds it, but its self-check keeps it from being used for P1b."""
    entries = warmed_copy(warmed, fresh)
    two, three = (json.loads((entries[n] / cache.MANIFEST).read_text()) for n in (2, 3))
    (entries[3] / cache.MANIFEST).write_text(json.dumps({**three, **{k: two[k] for k in forged}}))
    shutil.rmtree(entries[2])
    renamed = entries[3].with_name(entries[3].name.replace("aros_point_3-", "aros_point_2-"))
    entries[3].rename(renamed)
    no_compiler(monkeypatch, tmp_path)  # so that nothing is rebuilt: the fallback shows what was used
    nlp, removed, fallback = recorded(lambda: compile_instance(p1b()))
    assert nlp.engine == "sx" and not renamed.exists()
    assert len(removed) == 1 and "self-check" in removed[0]
    assert len(fallback) == 1 and "no C compiler" in fallback[0]


def test_a_fifo_in_a_warmed_entry_neither_hangs_nor_breaks_warm(warmed, fresh, monkeypatch, tmp_path):
    entries = warmed_copy(warmed, fresh)
    fifo(entries[2] / cache.LIBRARY)
    link_to_dev_zero(entries[3] / cache.LIBRARY)
    no_compiler(monkeypatch, tmp_path)
    with deadline(60):
        warm = run_cli("cache", "warm", "--objects", "2-3")
    err = warm.err
    assert warm.code == 0 and "not a regular file" in err and "no C compiler" in err
    assert len(err.splitlines()) == 2  # the entry removed, then why Pb takes the SX path
