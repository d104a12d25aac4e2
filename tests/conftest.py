"""The fixtures many test modules share: the packaged scenes, P1a built once, and the runs that
several modules read, each made once per session.

A shared run is read-only: a test that changes one works on a copy (support.runs.copy_run), and the session
fails at its end if a shared run's files differ from what its command wrote. Helpers that are not
fixtures (the CLI driver, synthetic records, HS071 …) are in tests/support. A test marked `serial`
runs with no other test beside it, also on pytest-xdist's workers (support/serial.py)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest
from support import serial
from support.cli import Ran, aros

from aros_bench.models.catalog import resolve_scene


def pytest_configure(config: pytest.Config) -> None:
    beside = "run with no other test beside it, also under pytest-xdist (support/serial.py)"
    config.addinivalue_line("markers", f"{serial.MARK}: {beside}")


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[object]:
    """Under pytest-xdist, each test in its turn (support/serial.py); without it, nothing to wait for."""
    if not hasattr(item.config, "workerinput"):
        return (yield)
    shared = item.config._tmp_path_factory.getbasetemp().parent  # the workers' common folder
    with serial.turn(shared, alone=item.get_closest_marker(serial.MARK) is not None):
        return (yield)


@pytest.fixture(scope="session")
def scenes():
    return {name: resolve_scene(f"{name}a", None, None)[0] for name in ("P1", "P2", "P3", "P4")}


@pytest.fixture(scope="session")
def robot(scenes):
    return scenes["P1"].robot


@pytest.fixture(scope="session")
def p1a_prepared(scenes):
    """P1a prepared (model, NLP on the flat SX path, build time), as a sweep prepares it."""
    from aros_bench.nlp.prepared import prepare
    from aros_bench.problem.instance import final_posture_instance

    return prepare(final_posture_instance(scenes["P1"]))


@pytest.fixture(scope="session")
def p1a_nlp(p1a_prepared):
    """P1a's compiled NLP, as a solver plugin is given it."""
    return p1a_prepared.nlp


def _files(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def _shared_run(tmp_path_factory, name: str, *args: str) -> Iterator[tuple[Path, Ran]]:
    """`aros-bench run ARGS --out …` once, its folder kept as it was written."""
    out = tmp_path_factory.mktemp(name) / "run"
    ran = aros("run", *args, "--out", out)
    assert ran.code == 0, ran.err
    written = _files(out)
    yield out, ran
    assert _files(out) == written, (
        f"a test changed the shared run {name} (change a copy: support.runs.copy_run)"
    )


@pytest.fixture(scope="session")
def p1a_run(tmp_path_factory) -> Iterator[Path]:
    """`run --problem P1a --solver ipopt`: one verified optimal Pa record."""
    for out, _ in _shared_run(tmp_path_factory, "p1a", "--problem", "P1a", "--solver", "ipopt"):
        yield out


@pytest.fixture(scope="session")
def p3a_run(tmp_path_factory) -> Iterator[Path]:
    """`run --problem P3a --solver ipopt`: one verified optimal Pa record of the wheel."""
    for out, _ in _shared_run(tmp_path_factory, "p3a", "--problem", "P3a", "--solver", "ipopt"):
        yield out


@pytest.fixture(scope="session")
def p1b_run(tmp_path_factory) -> Iterator[Path]:
    """`run --problem P1b --dt 0.1 --solver ipopt`: optimal on its grid, colliding between grid points
    (docs/model.md §12)."""
    args = ("--problem", "P1b", "--dt", "0.1", "--solver", "ipopt")
    for out, _ in _shared_run(tmp_path_factory, "p1b", *args):
        yield out


@pytest.fixture(scope="session")
def p1b_certified(tmp_path_factory) -> Iterator[tuple[Path, Ran]]:
    """`run --problem P1b --dt 0.1 --certify` (its default solver): the run's folder and what the
    command printed."""
    args = ("--problem", "P1b", "--dt", "0.1", "--certify")
    yield from _shared_run(tmp_path_factory, "p1b-certified", *args)
