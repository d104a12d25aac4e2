"""A sweep's plan before anything runs (sweep/config.py, sweep/planning.py): config entries distinct and
present, limits and sizes refused in one line, what a plan will cost, the dry run."""

from __future__ import annotations

from pathlib import Path

import pytest
from support.cli import aros, assert_one_line_exit_2

from aros_bench.sweep.runner import Sweep


@pytest.mark.parametrize(
    ("text", "key"),
    [
        ('problems = ["P1a", "P1a"]\nsolvers = ["ipopt"]\n', "problems"),
        ('problems = ["P1a"]\nsolvers = ["ipopt", "ipopt"]\n', "solvers"),
        ('problems = ["P1b"]\ndts = [0.1, 0.1]\nsolvers = ["ipopt"]\n', "dts"),
        ('problems = ["P1a"]\nsolvers = []\n', "solvers"),
    ],
    ids=["problem-twice", "solver-twice", "dt-twice", "no-solver"],
)
def test_config_entries_are_distinct_and_present(tmp_path, text, key):
    config = tmp_path / "c.toml"
    config.write_text(text)
    out = tmp_path / "out"
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", out), f"{config}: {key}")
    assert not (out / "records.jsonl").exists()


def test_one_grid_spelled_twice_is_refused(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1b"]\ndts = [0.5, 0.50000000001]\nsolvers = ["ipopt"]\n')
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", tmp_path / "o"), "same as 0.5")


@pytest.mark.parametrize("limit", ["inf", "nan", "0", "-1"])
def test_time_limit_must_be_a_positive_finite_number(tmp_path, limit):
    out = tmp_path / "out"
    assert_one_line_exit_2(
        aros("run", "--problem", "P1a", "--time-limit", limit, "--out", out), "--time-limit"
    )
    assert not out.exists()


def test_huge_plans_are_refused_unless_forced(tmp_path):
    out = tmp_path / "out"
    assert_one_line_exit_2(aros("run", "--problem", "P1a", "--starts", "1000000000", "--out", out), "--force")
    assert not out.exists()
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a"]\nsolvers = ["ipopt"]\nstarts = 10000000000\n')
    assert_one_line_exit_2(aros("bench", "--config", config, "--out", out), "10,000,000,000 solves")


def test_bench_dry_run_prints_the_plan_and_writes_nothing(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(
        'problems = ["P1a", "P1b"]\ndts = [0.1, 0.05]\nsolvers = ["ipopt", "snopt"]\nstarts = 2\n'
        "time_limit_s = 30\n"
    )
    out = tmp_path / "out"
    captured = aros("bench", "--config", config, "--out", out, "--dry-run", "-j", "2")
    assert captured.code == 0
    assert "12 solves" in captured.err  # (P1a + P1b at two Δ) × 2 solvers × 2 starts
    assert "at most about 3.5 min at -j 2" in captured.err  # 12 × (30 s + 5 s grace) / 2
    assert captured.out.count("ipopt") == 3 and not out.exists()


def test_a_fine_grid_says_what_it_will_cost(tmp_path, scenes):
    from aros_bench.models.catalog import resolve_instance
    from aros_bench.sweep.config import ProblemSpec, SweepConfig

    config = SweepConfig(None, (ProblemSpec("P1b", None, "b"),), (0.001,), ("ipopt",))
    notes: list[str] = []
    sweep = Sweep(config, tmp_path, 1, None, False, note=notes.append)
    sweep._say_cost(resolve_instance(scenes["P1"], "b", 0.001))
    sweep._say_cost(resolve_instance(scenes["P1"], "b", 0.025))  # small: nothing to say
    assert len(notes) == 1 and "N_T = 1000" in notes[0] and "GiB" in notes[0]


def test_a_deeply_nested_toml_is_one_line(tmp_path):
    """Item 22: 2000 levels of nesting were a RecursionError traceback."""
    config = tmp_path / "deep.toml"
    config.write_text("x = " + "[" * 2000 + "]" * 2000 + "\n")
    assert_one_line_exit_2(aros("bench", "--config", config, "--dry-run"), "nested too deeply")


def test_dry_run_estimates_from_a_past_run_of_the_same_cells():
    """Item 12: the paper sweep took about 2 minutes, its bound says 90; with --out naming a run of
    the same cells, the dry run also says what those records took, and writes nothing there."""
    import re

    before = sorted(p.name for p in Path("results/paper").iterdir())
    dry = aros("bench", "--config", "configs/paper.toml", "--dry-run", "-j", "2", "--out", "results/paper")
    assert dry.code == 0
    err = dry.err
    bound = float(re.search(r"at most about ([\d.]+) min", err)[1])
    estimate = float(re.search(r"about ([\d.]+) min judging by the records in results/paper", err)[1])
    assert 0 < estimate < bound / 10
    assert sorted(p.name for p in Path("results/paper").iterdir()) == before


def test_a_billion_starts_is_refused_even_forced(tmp_path):
    """Item 25: `run --starts 1000000000 --force` built the plan in memory (a MemoryError at 5.5 GB)."""
    args = ["run", "--problem", "P1a", "--starts", "1000000000", "--force", "--out", tmp_path / "o"]
    assert_one_line_exit_2(aros(*args), "even --force runs")
    assert not (tmp_path / "o").exists()
