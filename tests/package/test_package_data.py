"""The package's data outside a checkout: the configs and the baseline are found from any folder, and
pyproject.toml ships them."""

from pathlib import Path

import pytest
from support.paths import REPO


def test_configs_and_baseline_are_found_outside_a_checkout(tmp_path, monkeypatch):
    from aros_bench.report.regress import read_baseline
    from aros_bench.sweep.config import load_config

    monkeypatch.chdir(tmp_path)  # no configs/ or results/ here
    assert load_config(Path("configs/ci.toml")).solvers
    assert load_config(Path("configs/paper.toml")).problems
    assert len(read_baseline(Path("results/baseline.csv"))) > 0
    with pytest.raises(Exception, match="no such file"):
        load_config(Path("configs/no-such.toml"))


def test_package_data_lists_configs_and_the_baseline():
    import tomllib

    data = tomllib.loads((REPO / "pyproject.toml").read_text())
    setuptools = data["tool"]["setuptools"]
    assert setuptools["package-dir"]["aros_bench.configs"] == "configs"
    assert setuptools["package-dir"]["aros_bench.results"] == "results"
    assert setuptools["package-data"]["aros_bench.results"] == ["baseline.csv"]
    assert "aros_bench.configs" in setuptools["packages"]
