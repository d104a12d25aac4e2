"""The frame every LaTeX table of the report shares: a booktabs table float with a caption, a label
and a footnote under the tabular."""

from __future__ import annotations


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
