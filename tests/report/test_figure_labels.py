"""What the margins and objective figures say (issue 22 items 3 and 12), read off the matplotlib
objects after an Agg draw: the margins figure draws both clearances and its legend says which is
which and which curves are out of view; the objective figure's log ticks are plain numbers."""

from __future__ import annotations

import json

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

from matplotlib.backends.backend_agg import FigureCanvasAgg
from support.paths import REPO

from aros_bench.models.geometry import ellipsoid_margin
from aros_bench.models.margins import margins_at, object_names, theta_at
from aros_bench.report import margins_plot, profiles
from aros_bench.report.lookup import record_instance
from aros_bench.report.page import _motion_text
from aros_bench.report.ticks import plain_log_ticks
from aros_bench.robot.kinematics import NUMPY, posture

PAPER = REPO / "results" / "paper" / "records.jsonl"


def drawn(monkeypatch, module, make):
    """Call `make()` (which draws and saves one Figure through `module.save`) and return the Figure,
    drawn with the Agg canvas so that ticks and legend texts are final."""
    figures = []
    monkeypatch.setattr(module, "save", lambda fig, stem: figures.append(fig) or [])
    make()
    (fig,) = figures
    FigureCanvasAgg(fig).draw()
    return fig


def legend_texts(fig) -> list[str]:
    return [t.get_text() for legend in fig.legends for t in legend.get_texts()]


def by_gid(fig) -> dict[str, object]:
    return {line.get_gid(): line for ax in fig.axes for line in ax.get_lines() if line.get_gid()}


def paper_record(problem: str, dt: float, solver: str) -> dict:
    """Start 0, repeat 0 of an instance and solver in the committed paper run."""
    for line in PAPER.read_text().splitlines():
        record = json.loads(line)
        key = (record["problem"], record["dt"], record["solver"], record.get("start"), record.get("repeat"))
        if key == (problem, dt, solver, 0, 0):
            return record
    pytest.skip(f"results/paper has no {problem} Δ = {dt} {solver} record")


@pytest.fixture(scope="module")
def p3b_record():
    """The issue's example: P3b, Δ = 0.05, uno-filtersqp."""
    return paper_record("P3b", 0.05, "uno-filtersqp")


def zero_clearance_margins(instance, taus, theta_b) -> np.ndarray:
    """Per object the smallest margin over the spheres at clearance 0, from the geometry alone."""
    body = posture(instance.scene.robot, list(theta_at(instance, taus, theta_b)), NUMPY)
    objects = [*instance.scene.obstacles, instance.scene.target]
    return np.array(
        [
            np.min(
                [np.broadcast_to(ellipsoid_margin(c, r, obj, 0.0), taus.shape) for c, r in body.spheres],
                axis=0,
            )
            for obj in objects
        ]
    )


def test_margins_figure_draws_both_clearances(monkeypatch, p3b_record, tmp_path):
    instance, theta_b = record_instance(p3b_record)
    fig = drawn(
        monkeypatch,
        margins_plot,
        lambda: margins_plot.margins_figure(instance, theta_b, "uno-filtersqp", tmp_path / "m"),
    )
    lines = by_gid(fig)
    names = object_names(instance)
    assert set(lines) == {f"{kind}:{name}" for kind in ("model", "zero") for name in names}
    taus = np.array([0.2, 0.372, 0.6, 0.9])
    model = margins_at(instance, taus, theta_b).min(axis=1)
    zero = zero_clearance_margins(instance, taus, theta_b)
    for o, name in enumerate(names):
        for kind, expected in (("model", model[o]), ("zero", zero[o])):
            x, y = lines[f"{kind}:{name}"].get_data()
            k = np.searchsorted(x, taus)
            assert np.allclose(x[k], taus, atol=1e-12)
            assert np.allclose(y[k], expected, rtol=1e-9), (kind, name)
        assert np.all(model[o] <= zero[o] + 1e-12)  # a clearance only shrinks the margin
    # the numbers: below 1 with the model's clearances, the record's 1.081 at clearance 0
    o1 = names.index("O1")
    assert model[o1, 1] < 1.0
    assert zero[o1, 1] == pytest.approx(p3b_record["dense_min_margin"], abs=1e-9)
    texts = legend_texts(fig)
    assert any(t.startswith("solid: model's clearances") and "ε_obs = 5 mm" in t for t in texts)
    assert any(t.startswith("dashed: clearance 0") for t in texts)
    assert "smallest, clearance 0: 1.081 at τ = 0.372, sphere 19 vs O1" in texts
    assert any(t.startswith("smallest, model's clearances: 0.9") for t in texts)
    styles = {kind: lines[f"{kind}:O1"].get_linestyle() for kind in ("model", "zero")}
    assert styles["model"] == "-" and styles["zero"] != "-"


@pytest.mark.parametrize(
    ("problem", "solver", "far", "said"),
    [
        ("P2b", "ipopt", "O1", "O1 (obstacle): above 2.5 throughout, not in view"),  # O1 ≥ 4.1 here
        ("P4b", "uno-filtersqp", "O2", "O2 (obstacle): dashed above 2.5 throughout"),  # 2.28 / 2.72
    ],
)
def test_curves_above_the_axis_say_so(monkeypatch, tmp_path, problem, solver, far, said):
    instance, theta_b = record_instance(paper_record(problem, 0.05, solver))
    fig = drawn(
        monkeypatch,
        margins_plot,
        lambda: margins_plot.margins_figure(instance, theta_b, solver, tmp_path / "m"),
    )
    texts = legend_texts(fig)
    assert said in texts
    others = [t for t in texts if t.endswith(("(obstacle)", "(target)")) or "throughout" in t]
    assert len(others) == len(object_names(instance))
    assert [t for t in others if "above" in t] == [said]  # the objects in view say nothing of the kind
    (ax,) = fig.axes
    top = ax.get_ylim()[1]
    assert top == margins_plot.SHOWN_ABOVE
    kind = "model" if "not in view" in said else "zero"
    assert np.all(by_gid(fig)[f"{kind}:{far}"].get_ydata() > top)


def test_page_text_and_caption_name_their_clearance(p3b_record):
    text = _motion_text(p3b_record)
    assert "collision-free on the dense check (clearance 0; smallest margin 1.081 at τ = 0.372" in text
    certified = dict(p3b_record, certified=True)
    assert "certified in continuous time (the model's clearances)" in _motion_text(certified)
    caption = margins_plot.margins_caption(record_instance(p3b_record)[0])
    assert "Solid: the model's clearances (ε_obs = 5 mm; target ε0(1 − τ), ε0 = 10 mm)" in caption
    assert "dashed: clearance 0" in caption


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
    ids=["under-a-decade", "two-ratios", "over-a-decade", "three-decades"],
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
