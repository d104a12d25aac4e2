"""Where a figure of the report goes: one PNG (150 dpi) and one PDF beside it, for every figure
module (figures, margins_plot, profiles)."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

DPI = 150


def save(fig: Figure, stem: Path) -> list[Path]:
    """stem.png and stem.pdf."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_name(stem.name + ".png"), stem.with_name(stem.name + ".pdf")]
    fig.savefig(paths[0], dpi=DPI)
    fig.savefig(paths[1])
    return paths
