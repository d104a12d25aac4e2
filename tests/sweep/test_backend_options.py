"""A sweep's backend options on the command line (sweep/backends/dask_cluster.py): a scheduler address as a
user types it, and schemes we cannot serve refused in one line."""

from __future__ import annotations

import pytest
from support.cli import aros, assert_one_line_exit_2


def test_small_words():
    """Item 29: "local:2 " (a shell variable with a space) is local:2, not "needs N ≥ 1"."""
    from aros_bench.sweep.backends.dask_cluster import parse_scheduler

    assert parse_scheduler("local:2 ") == ("local", 2)
    assert parse_scheduler(" local: 1") == ("local", 1)


@pytest.mark.parametrize(
    ("scheme", "says"),
    [("tls", "TLS needs the client's certificates"), ("ucx", "ucx://")],
    ids=["tls", "ucx"],
)
def test_tls_and_ucx_schedulers_are_one_line(tmp_path, scheme, says):
    """Item 23: they were tracebacks (TLS expects a ssl_context; an abstract UCXConnector).
    Port 1 on loopback: nothing listens there, and nothing is reached."""
    pytest.importorskip("distributed")
    args = [
        "bench",
        "--config",
        "configs/smoke.toml",
        "--backend",
        "dask",
        "--scheduler",
        f"{scheme}://127.0.0.1:1",
    ]
    assert_one_line_exit_2(aros(*args, "--out", tmp_path / "o"), says)
    assert not (tmp_path / "o").exists()
