"""Each committed run's README.md is the page `aros-bench report RUN --no-figures` makes from its
records (`make results-pages` writes them), so a results page never drifts from its records."""

import pytest
from support.cli import aros
from support.paths import REPO

RUNS = ("paper", "continuous", "robustness", "suite", "global", "global-suite")


@pytest.mark.parametrize("run", RUNS)
def test_a_committed_runs_page_is_its_report(run, tmp_path, monkeypatch):
    monkeypatch.chdir(REPO)  # the page names the run as given: results/<run>
    out = tmp_path / f"{run}.md"
    assert aros("report", f"results/{run}", "--no-figures", "--out", out).code == 0
    committed = (REPO / "results" / run / "README.md").read_text(encoding="utf-8")
    stale = f"results/{run}/README.md is stale: make results-pages"
    assert out.read_text(encoding="utf-8") == committed, stale
