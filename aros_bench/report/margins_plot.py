"""The clearance margin over τ of one Pb motion: for each object, the smallest margin over the 21
spheres with the model's clearances (ε_obs; ε(τ) = ε0(1 − τ) for the target), the line 1 that the
rows ask for, the grid's instants and (adaptive) the instants the exchange method chose."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from ..models.margins import margins_at, object_names
from ..problem.instance import Instance
from .figures import save
from .motion import title

POINTS = 4001
SHOWN_ABOVE = 2.5  # margins above this are far from anything: the axis stops there


def margins_figure(
    instance: Instance,
    theta_b: np.ndarray,
    label: str,
    stem: Path,
    working: list[list] | None = None,
) -> list[Path]:
    """[png, pdf] of the margins over τ; `working` is an adaptive record's [[τ, sphere, object], …]."""
    taus = np.linspace(0.0, 1.0, POINTS)
    theta_b = np.asarray(theta_b, dtype=float)
    with np.errstate(all="ignore"):
        margins = margins_at(instance, taus, theta_b).min(axis=1)  # objects × τ
    names = object_names(instance)
    fig = Figure(figsize=(9.0, 4.8))
    ax = fig.subplots()
    colours = matplotlib.colormaps["tab10"](np.arange(10))
    for o, name in enumerate(names):
        role = "target" if o == len(names) - 1 else "obstacle"
        ax.plot(taus, margins[o], color=colours[o % 10], lw=1.6, label=f"{name} ({role})")
    ax.axhline(1.0, color="#d62728", lw=1.0, ls="--", label="margin 1: the rows' bound")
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
            values = margins[which, np.clip(np.searchsorted(taus, at), 0, POINTS - 1)]
            ax.plot(at, np.minimum(values, SHOWN_ABOVE), "v", color="black", ms=4.5,
                    label=f"instants the adaptive method added ({len(working)} rows)")  # fmt: skip
    low = float(np.nanmin(margins))
    ax.set_ylim(min(0.9, low - 0.05), SHOWN_ABOVE)
    ax.set_xlim(0.0, 1.0)
    ax.set_xlabel("normalised time τ = t/T")
    ax.set_ylabel("smallest margin Σ(...)² over the spheres")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=8.5, frameon=False)
    ax.set_title(f"Clearance margins — {title(instance, label)}", fontsize=11)
    fig.tight_layout()
    return save(fig, stem)
