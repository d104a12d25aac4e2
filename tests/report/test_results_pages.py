"""Each committed run's README.md is the page `aros-bench report RUN --no-figures` makes from its
records (`make results-pages` writes them), so a results page never drifts from its records."""

import importlib.util

import pytest
from support.cli import aros
from support.paths import REPO

RUNS = ("paper", "continuous", "robustness", "suite", "global", "global-suite", "panda", "panda-suite")


@pytest.mark.parametrize("run", RUNS)
def test_a_committed_runs_page_is_its_report(run, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)  # the page names the run as given: results/<run>
    out = tmp_path / f"{run}.md"
    assert aros("report", f"results/{run}", "--no-figures", "--out", out).code == 0
    committed = (REPO / "results" / run / "README.md").read_text(encoding="utf-8")
    stale = f"results/{run}/README.md is stale: make results-pages"
    assert out.read_text(encoding="utf-8") == committed, stale


def _generated_blocks():
    spec = importlib.util.spec_from_file_location(
        "generated_blocks", REPO / "scripts" / "generated_blocks.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.blocks


def test_the_robots_pages_tables_are_what_their_commands_print(monkeypatch):
    monkeypatch.chdir(REPO)
    page = (REPO / "results" / "robots.md").read_text(encoding="utf-8")
    lines = page.splitlines(keepends=True)
    found = _generated_blocks()(page)
    assert len(found) >= 3
    for first, end, args in found:
        answer = aros(*args)
        assert answer.code == 0, answer.err
        stale = f"results/robots.md is stale under `aros-bench {' '.join(args)}`: make results-pages"
        assert answer.out == "".join(lines[first:end]), stale
