"""What every LaTeX table of the report shares: text made safe for pdflatex (its special characters
escaped, the Unicode symbols our tables and notes use written as LaTeX), and a booktabs table float
with a caption, a label and a footnote under the tabular."""

from __future__ import annotations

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


def escape(text: str) -> str:
    """LaTeX's special characters escaped; everything else as it is."""
    return "".join(SPECIAL.get(ch, ch) for ch in text)


def latex_text(text: str) -> str:
    """Text for pdflatex: the special characters escaped and the Unicode symbols as LaTeX."""
    return "".join(SPECIAL.get(ch) or SYMBOLS.get(ch) or ch for ch in text)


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
