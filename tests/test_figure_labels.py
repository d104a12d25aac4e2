"""What the objective figure says (issue 22 item 12), read off the matplotlib objects after an Agg
draw: its log ticks are plain numbers."""

from __future__ import annotations

import matplotlib
import pytest

matplotlib.use("Agg")

from matplotlib.backends.backend_agg import FigureCanvasAgg

from aros_bench.report import profiles
from aros_bench.report.ticks import plain_log_ticks


def drawn(monkeypatch, module, make):
    """Call `make()` (which draws and saves one Figure through `module.save`) and return the Figure,
    drawn with the Agg canvas so that ticks and legend texts are final."""
    figures = []
    monkeypatch.setattr(module, "save", lambda fig, stem: figures.append(fig) or [])
    make()
    (fig,) = figures
    FigureCanvasAgg(fig).draw()
    return fig


# ------------------------------------------------------------------------------ the objective figure


def _objective_records(ratios: list[float]) -> list[dict]:
    """One Pa problem per ratio: ipopt at f = 1, snopt at f = ratio (both optimal)."""
    records = []
    for i, ratio in enumerate(ratios):
        for solver, f in (("ipopt", 1.0), ("snopt", ratio)):
            records.append(
                {
                    "problem": f"P{i + 1}a",
                    "part": "a",
                    "dt": None,
                    "solver": solver,
                    "status": "optimal",
                    "cpu_s": 1.0,
                    "objective": f,
                    "collision_free": None,
                    "max_violation": 0.0,
                    "feas_tol": 1e-6,
                    "start": 0,
                    "repeat": 0,
                    "M": 25,
                    "jobs": 1,
                    "x": [0.0] * 11,
                }
            )
    return records


def visible_tick_labels(ax) -> list[str]:
    low, high = ax.get_ylim()
    ticks = [*ax.yaxis.get_major_ticks(), *ax.yaxis.get_minor_ticks()]
    return [t.label1.get_text() for t in ticks if low <= t.get_loc() <= high and t.label1.get_text()]


@pytest.mark.parametrize(
    ("ratios", "expected"),
    [
        ([1.0], {"0.8", "0.9", "1"}),  # 0.77 … 1.6: under a decade, every minor tick named
        ([2.1, 1.3], {"1", "2", "3"}),
        ([17.0], {"1", "2", "5", "10", "20"}),  # over a decade: 2 × and 5 × named
        ([900.0], {"1", "10", "100", "1000"}),  # three decades: majors only
    ],
)
def test_objective_log_ticks_are_plain_numbers(monkeypatch, tmp_path, ratios, expected):
    records = _objective_records(ratios)
    fig = drawn(monkeypatch, profiles, lambda: profiles.objective_figure(records, tmp_path / "o"))
    (ax,) = fig.axes
    labels = visible_tick_labels(ax)
    assert not [t for t in labels if "×10" in t or "times" in t or "$" in t], labels
    assert expected <= set(labels), labels
    for text in labels:
        float(text)  # every label reads as a number


def test_plain_log_ticks_on_any_axis():
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.subplots()
    ax.set_yscale("log")
    ax.set_ylim(0.3, 4.0)
    plain_log_ticks(ax.yaxis)
    FigureCanvasAgg(fig).draw()
    labels = visible_tick_labels(ax)
    assert {"0.5", "1", "2"} <= set(labels) and not [t for t in labels if "times" in t], labels
