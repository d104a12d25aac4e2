"""How every table of the report writes its text, once: numbers and missing values (EMPTY, the
one mark of a cell with nothing to show), the Markdown grid, and LaTeX (its special characters
escaped, the Unicode symbols of our tables and notes written as LaTeX, the marks after a number or
standing alone, the booktabs float around a tabular).

The tables themselves (report/spec.py and the table modules) say what a cell holds; this module
says how it is written, so that a Markdown grid, an escaped % or a missing number reads the same in
every table.
"""

from __future__ import annotations

import math
import sys
from typing import Any

from .cells import COIN_FLIP_MARK

# ------------------------------------------------------------------------------------------ numbers

EMPTY = "—"  # a cell with nothing to show, in every table (LaTeX: ---)


def missing(value: object) -> bool:
    """None, NaN, or pandas' NA (a value can be pandas' only once pandas is loaded: the tables that
    need no frame never load it)."""
    if value is None:
        return True
    pandas = sys.modules.get("pandas")
    if pandas is not None:
        return bool(pandas.isna(value))
    return isinstance(value, float) and math.isnan(value)


def fixed(value: Any, digits: int) -> str:
    """A number with `digits` decimals, or EMPTY when it is missing."""
    return EMPTY if missing(value) else f"{value:.{digits}f}"


def share(part: Any, whole: Any) -> str:
    """k/n of two counts, or EMPTY when either is missing."""
    if missing(part) or missing(whole):
        return EMPTY
    return f"{int(part)}/{int(whole)}"


def yes_no(value: object) -> str:
    return EMPTY if missing(value) else ("yes" if value else "no")


def text_or_empty(value: object) -> str:
    return EMPTY if missing(value) else str(value)


# ----------------------------------------------------------------------------------------- markdown


def markdown_cell(text: str) -> str:
    """A cell's text inside a pipe table: a | would end the cell."""
    return text.replace("|", r"\|")


def markdown_grid(header: list[str], rows: list[list[str]]) -> list[str]:
    """A pipe table, columns padded to their widest cell (at least 3), the first left-aligned and the
    others right-aligned. The texts are written as given (escape them with `markdown_cell`)."""
    widths = [max(len(line[i]) for line in [header, *rows]) for i in range(len(header))]
    widths = [max(w, 3) for w in widths]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    rule = "| " + " | ".join(("-" * w if i == 0 else "-" * (w - 1) + ":") for i, w in enumerate(widths))
    return [line(header), rule + " |", *(line(r) for r in rows)]


# -------------------------------------------------------------------------------------------- LaTeX

SPECIAL = {
    "\\": r"\textbackslash{}",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\textasciitilde{}",
    "^": r"\textasciicircum{}",
}
SYMBOLS = {
    "−": "$-$",
    "–": "--",
    "—": "---",
    "·": r"$\cdot$",
    "×": r"$\times$",
    "±": r"$\pm$",
    "≤": r"$\le$",
    "≥": r"$\ge$",
    "≈": r"$\approx$",
    "→": r"$\to$",
    "…": r"\ldots{}",
    "†": r"$\dagger$",
    "‡": r"$\ddagger$",
    "°": r"$^{\circ}$",
    "Δ": r"$\Delta$",
    "τ": r"$\tau$",
    "θ": r"$\theta$",
    "ε": r"$\varepsilon$",
    "μ": r"$\mu$",
    "σ": r"$\sigma$",
    "ρ": r"$\rho$",
    "∫": r"$\int$",
    "‖": r"$\|$",
    "√": r"$\surd$",
    "²": r"$^2$",
    "³": r"$^3$",
    "⁵": r"$^5$",
    "<": r"$<$",
    ">": r"$>$",
    "|": r"\textbar{}",
}
# The marks of the cells (cells.MARKS and the coin-flip's): after a number they are superscripts,
# standing alone in a cell they are symbols.
MARK_AFTER_NUMBER = {"": "", "°": r"$^{\circ}$", "*": r"$^{*}$", "#": r"$^{\#}$", COIN_FLIP_MARK: r"$^{?}$"}
MARK_ALONE = {"#": r"\#", "†": r"$\dagger$", "‡": r"$\ddagger$"}


def latex_escape(text: str) -> str:
    """LaTeX's special characters escaped; everything else as it is."""
    return "".join(SPECIAL.get(ch, ch) for ch in text)


def latex_text(text: str) -> str:
    """Text for pdflatex: the special characters escaped and the Unicode symbols as LaTeX."""
    return "".join(SPECIAL.get(ch) or SYMBOLS.get(ch) or ch for ch in text)


def latex_mark(mark: str) -> str:
    """A cell's mark after its number, in LaTeX."""
    return MARK_AFTER_NUMBER[mark]


def latex_symbol(mark: str) -> str:
    """A mark that stands alone in its cell, in LaTeX."""
    return MARK_ALONE[mark]


def float_head(caption_tex: str, label: str) -> list[str]:
    """The lines that open the float (the caption already in LaTeX; its full stop added here)."""
    return [
        r"% requires \usepackage{booktabs}",
        r"\begin{table}[htbp]",
        r"\centering",
        rf"\caption{{{caption_tex}.}}",
        rf"\label{{{label}}}",
    ]


def float_foot(note_tex: str) -> list[str]:
    """The lines that close the tabular and the float, with the footnote (in LaTeX) between."""
    return [
        r"\bottomrule",
        r"\end{tabular}",
        "",
        r"\smallskip",
        r"{\footnotesize " + note_tex + "}",
        r"\end{table}",
    ]
