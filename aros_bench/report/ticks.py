"""Plain tick labels on a log axis: 0.8, 1, 2, 5, 10 rather than matplotlib's default "2×10⁰"."""

from __future__ import annotations

import math

from matplotlib.axis import Axis
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

ALL_MINOR_BELOW = 1.0  # decades shown: below one, every minor tick (2 … 9 ×) is labelled
SOME_MINOR_BELOW = 2.5  # below this, only 2 × and 5 ×; beyond it, none (they would overlap)


def plain_number(value: float, _position: float | None = None) -> str:
    """A tick value as a plain decimal number: 0.5, 1, 2, 1000; 1e+06 from a million on."""
    return f"{value:.6g}"


def plain_log_ticks(axis: Axis) -> None:
    """Label a log axis's ticks as plain numbers, the minor ones as far as its span allows.
    Call it after the axis's limits are set: the span decides which minor ticks carry labels."""
    low, high = sorted(axis.get_view_interval())
    decades = math.log10(high / low) if low > 0 else math.inf
    axis.set_major_locator(LogLocator(base=10.0))
    axis.set_major_formatter(FuncFormatter(plain_number))
    if decades < ALL_MINOR_BELOW:
        axis.set_minor_locator(LogLocator(base=10.0, subs=range(2, 10)))
        axis.set_minor_formatter(FuncFormatter(plain_number))
    elif decades < SOME_MINOR_BELOW:
        axis.set_minor_locator(LogLocator(base=10.0, subs=(2.0, 5.0)))
        axis.set_minor_formatter(FuncFormatter(plain_number))
    else:
        axis.set_minor_locator(LogLocator(base=10.0, subs=range(2, 10)))
        axis.set_minor_formatter(NullFormatter())
