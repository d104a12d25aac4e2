"""A new user's rough edges (issue 22), one test each: the progress line counts troubled solves by
status as the summary does (item 4), and lists may be comma-separated (item 6)."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest
from support.fake_solvers import FakeSolver
from support.paths import REPO

from aros_bench.cli.progress import plain_lines
from aros_bench.solvers import registry
from aros_bench.solvers.base import Claim, SolveResult
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep


class OutOfTime(FakeSolver):
    name = "test-out-of-time"

    def solve(self, nlp, options, limits):
        return SolveResult(x=None, claim=Claim.TIME_LIMIT, solver_status="stopped at its limit")


class Crashes(FakeSolver):
    name = "test-crashes"

    def solve(self, nlp, options, limits):
        os.kill(os.getpid(), signal.SIGABRT)
        return SolveResult(x=None, claim=Claim.CONVERGED, solver_status="unreachable")


@pytest.fixture
def troubled():
    for plugin in (OutOfTime, Crashes):
        registry.register(plugin.name, plugin)
    yield
    for plugin in (OutOfTime, Crashes):
        registry.unregister(plugin.name)


def test_progress_names_time_limits_and_errors_apart(tmp_path, troubled, capsys):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["test-out-of-time", "test-crashes", "ipopt"]\n')
    sweep = Sweep(
        load_config(config), tmp_path / "run", jobs=1, repeats=None, resume=False, progress=plain_lines()
    )
    counts = sweep.execute()
    assert counts["time_limit"] == 1 and counts["error"] == 1 and counts["optimal"] == 1
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "1 time_limit, 1 error" in last
    assert "errors" not in last


def test_solver_lists_may_be_comma_separated(tmp_path, capsys):
    """Issue 22, item 6: `--solver a,b` is `--solver a --solver b`."""
    from aros_bench.cli.app import main

    out = tmp_path / "run"
    args = ["run", "--problem", "P1a", "--solver", "ipopt,uno-filtersqp", "--solver", "scipy-slsqp"]
    assert main([*args, "--json", "--out", str(out)]) == 0
    solvers = [line.split('"solver": "')[1].split('"')[0] for line in capsys.readouterr().out.splitlines()]
    assert solvers == ["ipopt", "uno-filtersqp", "scipy-slsqp"]


def test_table_4_is_the_verdict_statistics(capsys):
    """Item 11: the docs call it Table 4, so `--table 4` prints what `--table stats` does."""
    from aros_bench.cli.app import main

    assert main(["table", "results/robustness", "--table", "4"]) == 0
    four = capsys.readouterr().out
    assert main(["table", "results/robustness", "--table", "stats"]) == 0
    assert four == capsys.readouterr().out and "Verdicts over K starts" in four


def test_a_stale_reference_blocks_only_the_pb_and_names_the_fix(tmp_path, capsys):
    """Item 5: with the target moved, [reference] no longer holds, but Pa does not use it."""

    from aros_bench.cli.app import main

    text = (REPO / "problems" / "P1.toml").read_text()
    moved = tmp_path / "moved.toml"
    moved.write_text(text.replace("position = [-600.0, 500.0, 1075.0]", "position = [-600.0, 450.0, 1075.0]"))
    assert main(["run", "--scene", str(moved), "--part", "a", "--out", str(tmp_path / "a")]) == 0
    capsys.readouterr()
    args = ["run", "--scene", str(moved), "--part", "b", "--dt", "0.1", "--out", str(tmp_path / "b")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "not a feasible final posture" in err and f"aros-bench reference {moved}" in err


def test_run_certify_shows_the_certificates_margin_and_where(tmp_path, capsys):
    """Item 8: `certified False` alone does not say by how much or where; the table shows the margin
    and its row (τ, sphere, object), and the record's certified_where is that row."""
    from aros_bench.cli.app import main
    from aros_bench.models.catalog import resolve_instance, resolve_scene
    from aros_bench.models.margins import RowKey, row_values
    from aros_bench.store.reading import read_records

    out = tmp_path / "c"
    assert main(["run", "--problem", "P1b", "--dt", "0.1", "--certify", "--out", str(out)]) == 0
    header, *rows = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert header.split()[-2:] == ["certified_min_margin", "certified_where"]  # the last columns
    (record,) = read_records(out)
    where = record["certified_where"]
    shown = f"τ={where['tau']:.4g} sphere {where['sphere']} vs {where['object']}"
    assert rows[-1].endswith(shown)
    assert float(rows[-1].removesuffix(shown).split()[-1]) == pytest.approx(
        record["certified_min_margin"], rel=1e-5
    )
    scene, _ = resolve_scene("P1b", None, None)
    instance = resolve_instance(scene, "b", 0.1)
    key = RowKey(where["tau"], where["sphere"], where["object"])
    (value,) = row_values(instance, [key], np.array(record["x"]))
    if record["certified"]:  # the bound's row, at its interval's midpoint: at or above the bound
        assert value >= record["certified_min_margin"] - 1e-12
    else:  # the counterexample: the value found there
        assert value == pytest.approx(record["certified_min_margin"], abs=1e-9)


def test_a_deeply_nested_toml_is_one_line(tmp_path, capsys):
    """Item 22: 2000 levels of nesting were a RecursionError traceback."""
    from aros_bench.cli.app import main

    config = tmp_path / "deep.toml"
    config.write_text("x = " + "[" * 2000 + "]" * 2000 + "\n")
    assert main(["bench", "--config", str(config), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "nested too deeply" in err


def test_small_words():
    """Item 29: "local:2 " (a shell variable with a space) is local:2, not "needs N ≥ 1"."""
    from aros_bench.sweep.backends.dask_cluster import parse_scheduler

    assert parse_scheduler("local:2 ") == ("local", 2)
    assert parse_scheduler(" local: 1") == ("local", 1)


def test_starts_best_on_a_one_start_run_says_so(capsys):
    """Item 12: --starts best on a run of start 0 alone says it has one start."""
    from aros_bench.cli.app import main

    assert main(["table", "results/paper", "--starts", "best"]) == 0
    assert "has one start per solve" in capsys.readouterr().err
    assert main(["table", "results/robustness", "--starts", "best"]) == 0
    assert "one start" not in capsys.readouterr().err


def test_dry_run_estimates_from_a_past_run_of_the_same_cells(capsys):
    """Item 12: the paper sweep took about 2 minutes, its bound says 90; with --out naming a run of
    the same cells, the dry run also says what those records took, and writes nothing there."""
    import re
    from pathlib import Path

    from aros_bench.cli.app import main

    before = sorted(p.name for p in Path("results/paper").iterdir())
    args = ["bench", "--config", "configs/paper.toml", "--dry-run", "-j", "2", "--out", "results/paper"]
    assert main(args) == 0
    err = capsys.readouterr().err
    bound = float(re.search(r"at most about ([\d.]+) min", err)[1])
    estimate = float(re.search(r"about ([\d.]+) min judging by the records in results/paper", err)[1])
    assert 0 < estimate < bound / 10
    assert sorted(p.name for p in Path("results/paper").iterdir()) == before


def _quick_start(page: str, heading: str) -> list[list[str]]:
    """The `aros-bench` lines of the first sh block after `heading` in `page`."""
    import shlex

    text = (REPO / page).read_text()
    block = text.split(heading, 1)[1].split("```sh", 1)[1].split("```", 1)[0]
    lines = [line.split(" #", 1)[0].strip() for line in block.splitlines()]
    return [shlex.split(line)[1:] for line in lines if line.startswith("aros-bench ")]


@pytest.mark.parametrize(
    ("page", "heading", "at_least"),
    [("docs/quickstart.md", "# Quick start", 21), ("README.md", "## Quick start", 8)],
    ids=["docs-quickstart-every-command", "readme-ten-commands"],
)
def test_the_quick_start_parses_and_writes_only_under_the_users_folders(page, heading, at_least):
    """Item 1: every quick-start line is a command line the CLI takes (click parses it), every sweep
    has its own --out under results/mine/, and the configs it names exist: in docs/quickstart.md,
    which lists every command (more than 20), and in the README's short list."""
    from pathlib import Path

    import click

    from aros_bench.cli.app import cli

    commands = _quick_start(page, heading)
    assert len(commands) >= at_least
    outs = []
    for args in commands:
        command = cli.get_command(click.Context(cli), args[0])
        assert command is not None, args
        if isinstance(command, click.Group):
            command, args = command.get_command(click.Context(command), args[1]), args[1:]
        command.make_context(args[0], list(args[1:]))  # raises on an unknown flag or a bad choice
        if "--out" in args:
            outs.append(args[args.index("--out") + 1])
        if "--config" in args:
            assert Path(args[args.index("--config") + 1]).is_file()
    assert all(out.startswith("results/mine/") for out in outs), outs
    sweeps = [args[args.index("--out") + 1] for args in commands if args[0] == "bench" and "--out" in args]
    assert len(sweeps) == len(set(sweeps)), "two sweeps into one folder"


def test_a_billion_starts_is_refused_even_forced(tmp_path, capsys):
    """Item 25: `run --starts 1000000000 --force` built the plan in memory (a MemoryError at 5.5 GB)."""
    from aros_bench.cli.app import main

    args = ["run", "--problem", "P1a", "--starts", "1000000000", "--force", "--out", str(tmp_path / "o")]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "even --force runs" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    ("scheme", "says"), [("tls", "TLS needs the client's certificates"), ("ucx", "ucx://")]
)
def test_tls_and_ucx_schedulers_are_one_line(tmp_path, capsys, scheme, says):
    """Item 23: they were tracebacks (TLS expects a ssl_context; an abstract UCXConnector).
    Port 1 on loopback: nothing listens there, and nothing is reached."""
    from aros_bench.cli.app import main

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
    assert main([*args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and says in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


class ExitsQuietly(FakeSolver):
    """Ends its worker as a solver does that outgrows the address-space cap inside C code."""

    name = "test-exits"

    def solve(self, nlp, options, limits):
        os._exit(1)


def test_a_worker_that_exits_without_a_record_names_the_memory_cap(tmp_path):
    """Item 29: "exited with status 1 and no record" alone did not say a cap was in force."""
    from aros_bench.store.reading import read_records

    registry.register(ExitsQuietly.name, ExitsQuietly)
    try:
        config = tmp_path / "c.toml"
        config.write_text('problems = ["P1a"]\nsolvers = ["test-exits"]\n')
        Sweep(load_config(config), tmp_path / "run", jobs=1, repeats=None, resume=False).execute()
    finally:
        registry.unregister(ExitsQuietly.name)
    (record,) = read_records(tmp_path / "run")
    assert record["status"] == "error" and "memory cap is" in record["message"]


def test_list_runs_finds_every_run_under_a_folder(tmp_path, capsys):
    """Item 13: `list runs` shows each run with its date, record count and status summary."""
    import json
    from pathlib import Path

    from aros_bench.cli.app import main

    held = [json.loads(line) for line in Path("results/paper/records.jsonl").read_text().splitlines()[:3]]
    statuses = ("optimal", "optimal", "time_limit")
    for name in ("a", "deeper/b"):
        folder = tmp_path / name
        folder.mkdir(parents=True)
        records = [
            r | {"timestamp": "2026-12-21T08:00:00+00:00", "status": s}
            for r, s in zip(held, statuses, strict=True)
        ]
        (folder / "records.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (tmp_path / "empty").mkdir()
    assert main(["list", "runs", "--under", str(tmp_path), "--json"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["run"] for r in rows] == [str(tmp_path / "a"), str(tmp_path / "deeper/b")]
    assert rows[0]["records"] == 3 and rows[0]["statuses"] == "optimal 2, time_limit 1"
    assert rows[0]["date"] == "2026-12-21"
    assert main(["list", "runs", "--under", str(tmp_path / "nowhere")]) == 2


def test_report_without_figures_keeps_the_tables_and_draws_nothing(tmp_path):
    """Item 13: `report --no-figures`: the page in seconds, every section but the figures."""
    from aros_bench.cli.app import main

    page = tmp_path / "r.md"
    assert main(["report", "results/paper", "--out", str(page), "--no-figures"]) == 0
    text = page.read_text()
    assert "## Tables 1–2" in text and "Shifted geometric mean" in text
    assert "![" not in text and "Not drawn (`report --no-figures`)" in text
    assert not (tmp_path / "r-figures").exists() or not any((tmp_path / "r-figures").iterdir())
    # item 13: a contents line whose links reach the page's sections, in Markdown and HTML alike
    from aros_bench.report.page import heading_slug

    contents = next(line for line in text.splitlines() if line.startswith("**Contents:**"))
    sections = [line[3:] for line in text.splitlines() if line.startswith("## ")]
    assert contents.count("](#") == len(sections) > 3
    html = page.with_suffix(".html").read_text()
    assert all(f'<h2 id="{heading_slug(title)}"' in html for title in sections)
    assert heading_slug("Tables 1–2") == "tables-12" and heading_slug("Motions (Pb)") == "motions-pb"


def test_reference_takes_its_solver_starts_and_limit(tmp_path, capsys):
    """Item 13: `reference --solver --starts --time-limit`; the file says how θf was obtained."""
    import shutil

    from aros_bench.cli.app import main

    scene = tmp_path / "mine.toml"
    shutil.copy("problems/P2.toml", scene)
    args = ["reference", str(scene), "--solver", "uno-filtersqp", "--starts", "2", "--time-limit", "10"]
    assert main(args) == 0
    assert "--solver uno-filtersqp --starts 2" in scene.read_text()
    before = scene.read_text()
    assert main(["reference", str(scene), "--solver", "nosuch"]) == 2
    assert main(["reference", str(scene), "--time-limit", "-1"]) == 2
    assert scene.read_text() == before


def test_table_compare_and_report_filter_by_problem_and_solver(tmp_path, capsys):
    """Item 13: --problem/--solver on table, compare and report keep only those records."""
    from aros_bench.cli.app import main

    assert main(["table", "results/paper", "--table", "1", "--problem", "P1a,P2a", "--solver", "ipopt"]) == 0
    text = capsys.readouterr().out
    assert "P1a (M=45)" in text and "P2a (M=66)" in text and "P3a" not in text
    assert "| ipopt " in text and "snopt" not in text
    assert (
        main(
            [
                "compare",
                "results/paper",
                "results/robustness",
                "--problem",
                "P3b",
                "--solver",
                "ipopt",
                "--json",
            ]
        )
        == 0
    )
    rows = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert rows and all('"problem": "P3b"' in row and '"solver": "ipopt"' in row for row in rows)
    page = tmp_path / "r.md"
    args = ["report", "results/paper", "--out", str(page), "--no-figures", "--solver", "uno-filtersqp"]
    assert main(args) == 0
    assert "uno-filtersqp" in page.read_text() and "| scipy-slsqp" not in page.read_text()
    assert main(["table", "results/paper", "--solver", "ipopt-lbgfs"]) == 2  # a misspelt name: one line
    assert "keep no record" in capsys.readouterr().err
