import pytest

from aros_bench.models.catalog import resolve_scene


@pytest.fixture(scope="session")
def scenes():
    return {name: resolve_scene(f"{name}a", None, None)[0] for name in ("P1", "P2", "P3", "P4")}


@pytest.fixture(scope="session")
def robot(scenes):
    return scenes["P1"].robot
