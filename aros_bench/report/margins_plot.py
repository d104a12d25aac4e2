"""The clearance margin over τ of one Pb motion, per object the smallest margin over the 21 spheres
with two clearances, drawn in the object's colour:
- solid: the model's clearances (ε_obs for an obstacle, ε(τ) = ε0(1 − τ) for the target), what Pb's
  rows ask to be ≥ 1 at the grid's instants and the certificate proves on all of [0, 1];
- dashed: clearance 0, what the dense check and the report's text ("collision-free … smallest
  margin") judge; ≥ 1 means no sphere inside the object.

Both are marked at their smallest, with the line 1, the grid's instants and (adaptive) the instants
the exchange method chose. The axis stops at SHOWN_ABOVE: a curve that leaves it is cut at the top
edge, and an object whose curves never come below it says so in the legend."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from ..judge.independent import DenseCheck, clearance_margins, dense_check
from ..models.margins import margins_at, object_names
from ..problem.instance import Instance
from .figure_files import save
from .motion import postures, title

POINTS = 4001
SHOWN_ABOVE = 2.5  # margins above this are far from anything: the axis stops there
MODEL, ZERO = "model", "zero"  # the two clearances; a curve's gid is "<clearance>:<object>"
ZERO_STYLE: dict[str, Any] = {"ls": (0, (4, 2)), "lw": 1.3, "alpha": 0.75}


@dataclass(frozen=True)
class MarginCurves:
    """Per object (obstacles, then the target) the smallest margin over the spheres at each τ."""

    names: list[str]
    taus: np.ndarray  # K
    model: np.ndarray  # objects × K, the model's clearances
    zero: np.ndarray  # objects × K, clearance 0


def margin_curves(instance: Instance, taus: np.ndarray, theta_b: np.ndarray) -> MarginCurves:
    """Both curves of every object: margins_at (the rows' clearances) and the dense check's
    clearance_margins (clearance 0), so the figure agrees with the rows and with the text."""
    taus = np.asarray(taus, dtype=float)
    theta_b = np.asarray(theta_b, dtype=float)
    with np.errstate(all="ignore"):
        model = margins_at(instance, taus, theta_b).min(axis=1)
        _, zero = clearance_margins(instance, postures(instance, taus, theta_b)[1], taus.size)
    return MarginCurves(object_names(instance), taus, model, zero.min(axis=1))


def clearance_text(instance: Instance) -> str:
    """The model's clearances of a scene in words, e.g. 'ε_obs = 5 mm; target ε0(1 − τ), ε0 = 10 mm'."""
    scene = instance.scene
    obstacle, target = scene.obstacle_clearance_mm, scene.target_clearance0_mm
    return f"ε_obs = {obstacle:g} mm; target ε0(1 − τ), ε0 = {target:g} mm"


def margins_caption(instance: Instance) -> str:
    """The page's caption under the margins figure: which curve uses which clearance."""
    return (
        f"Clearance margins: per object, the smallest Σ(…)² over the {instance.scene.robot.n_spheres} "
        "spheres. Solid: the model's "
        f"clearances ({clearance_text(instance)}), which Pb's rows ask to be ≥ 1 at the grid's "
        "instants (and the certificate on all of [0, 1]); dashed: clearance 0, the dense check that "
        f"the text above quotes. Curves above {SHOWN_ABOVE:g} leave the top edge."
    )


def _legend_name(name: str, role: str, model: np.ndarray, zero: np.ndarray) -> str:
    label = f"{name} ({role})"
    if np.nanmin(model) > SHOWN_ABOVE:
        return f"{label}: above {SHOWN_ABOVE:g} throughout, not in view"
    if np.nanmin(zero) > SHOWN_ABOVE:
        return f"{label}: dashed above {SHOWN_ABOVE:g} throughout"
    return label


def _spot(value: float, tau: float, where: str) -> str:
    shown = f"{value:.3f}" + (f", above {SHOWN_ABOVE:g}" if value > SHOWN_ABOVE else "")
    return f"{shown} at τ = {tau:.3f}{where}"


def _mark_smallest(ax: Axes, curves: MarginCurves, dense: DenseCheck) -> None:
    """Circle the smallest margin with the model's clearances and diamond the dense check's
    (clearance 0: the number the page's text gives), each named in the legend."""
    o, k = np.unravel_index(int(np.nanargmin(curves.model)), curves.model.shape)
    spot = _spot(curves.model[o, k], curves.taus[k], f" vs {curves.names[o]}")
    ax.plot(curves.taus[k], curves.model[o, k], "o", mfc="none", mec="black", ms=7, mew=1.2,
            label=f"smallest, model's clearances: {spot}")  # fmt: skip
    where = dense.where or {}
    if where.get("tau") is not None:
        spot = _spot(
            dense.min_margin, float(where["tau"]), f", sphere {where['sphere']} vs {where['object']}"
        )
        ax.plot(float(where["tau"]), dense.min_margin, "D", mfc="none", mec="black", ms=6, mew=1.2,
                label=f"smallest, clearance 0: {spot}")  # fmt: skip


def margins_figure(
    instance: Instance,
    theta_b: np.ndarray,
    label: str,
    stem: Path,
    working: list[list] | None = None,
    dense: DenseCheck | None = None,
) -> list[Path]:
    """[png, pdf] of the margins over τ; `working` is an adaptive record's [[τ, sphere, object], …],
    `dense` the motion's dense check (computed when not given)."""
    theta_b = np.asarray(theta_b, dtype=float)
    curves = margin_curves(instance, np.linspace(0.0, 1.0, POINTS), theta_b)
    taus, names = curves.taus, curves.names
    dense = dense or dense_check(instance, theta_b)
    fig = Figure(figsize=(9.0, 5.6), layout="constrained")  # constrained: room for the legend below
    ax = fig.subplots()
    colours = matplotlib.colormaps["tab10"](np.arange(10))
    for o, name in enumerate(names):
        role = "target" if o == len(names) - 1 else "obstacle"
        colour = colours[o % 10]
        text = _legend_name(name, role, curves.model[o], curves.zero[o])
        ax.plot(taus, curves.model[o], color=colour, lw=1.7, label=text, gid=f"{MODEL}:{name}")
        ax.plot(taus, curves.zero[o], color=colour, gid=f"{ZERO}:{name}", **ZERO_STYLE)
    ax.plot([], [], color="0.3", lw=1.7, label=f"solid: model's clearances, {clearance_text(instance)}")
    ax.plot([], [], color="0.3", label="dashed: clearance 0 (the dense check, as the text)", **ZERO_STYLE)
    ax.axhline(
        1.0, color="#d62728", lw=1.0, ls="--", label="margin 1: the rows' bound (solid), contact (dashed)"
    )

    _mark_smallest(ax, curves, dense)
    grid = instance.bounce_grid
    for i in grid.interior:
        ax.axvline(grid.tau(i), color="0.75", lw=0.6, zorder=0)
    ax.plot([], [], color="0.75", lw=0.6, label=f"grid instants (Δ = {grid.dt:g})")
    if working:
        index = {name: o for o, name in enumerate(names)}
        rows = [(float(t), index[str(obj)]) for t, _, obj in working if str(obj) in index]
        if rows:
            at = np.array([t for t, _ in rows])
            which = np.array([o for _, o in rows])
            values = curves.model[which, np.clip(np.searchsorted(taus, at), 0, POINTS - 1)]
            ax.plot(at, np.minimum(values, SHOWN_ABOVE), "v", color="black", ms=4.5,
                    label=f"instants the adaptive method added ({len(working)} rows)")  # fmt: skip
    ax.set_ylim(min(0.9, float(np.nanmin(curves.model)) - 0.05), SHOWN_ABOVE)
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("normalised time τ = t/T")
    ax.set_ylabel(f"smallest margin Σ(...)² over the {instance.scene.robot.n_spheres} spheres")
    ax.grid(True, lw=0.4, alpha=0.5)
    fig.legend(loc="outside lower center", ncol=2, fontsize=8, frameon=False)
    ax.set_title(f"Clearance margins — {title(instance, label)}", fontsize=11)
    return save(fig, stem)
