"""The table protocol: every table of the report is a spec, and its three formats are written from
the spec's parts, once, here.

A spec says what its table is made of, from a model (what the table is built from: Table 3's rows,
Table 4's statistics, the cells of Tables 1–2, the rows of a comparison):
- `frame(model)`: the long form, which CSV prints as it is;
- `columns`: the printed header; `blocks(model)`: the printed cells, in blocks under an optional
  title (Table 3's problem, Table 4's instance; one untitled block for a flat table);
- `caption(model)` and `notes(model)`: plain text, the notes a list of paragraphs;
- `label`: the LaTeX label; `tabular`: LaTeX's column types.

Markdown: the bold title, then each block (its title in italics, then a grid), then the notes; a
table without rows says `empty` instead, or, when it has no `empty`, goes straight to its notes.
LaTeX: a booktabs float, each block under a \\midrule (a titled block with its title across the
columns), the notes as its footnote. `tex` writes a text in LaTeX, and a spec changes it, or
`latex_cells`, where its cells need more (Table 3's marks, the motion table's minus signs). A table
whose layout is not a grid of blocks (Tables 1–2: two header rows, halves) writes its own
`markdown` and `latex` from the same parts.

`RecordTable` is a spec that the `table` command can look up (report/tables.py): it builds its
model from one run's records.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Generic, TypeVar

from .format import float_foot, float_head, latex_text, markdown_cell, markdown_grid

if TYPE_CHECKING:
    import pandas as pd

    from ..judge.record_view import RecordView

FORMATS = ("markdown", "csv", "latex")
Model = TypeVar("Model")


def check_format(fmt: str) -> None:
    if fmt not in FORMATS:
        raise ValueError(f"unknown table format {fmt!r}: use one of {', '.join(FORMATS)}")


@dataclass(frozen=True)
class Block:
    """Rows of printed cells (plain text) under an optional title."""

    title: str | None
    rows: list[list[str]]


class TableSpec(Generic[Model]):
    """One table of the report: its parts, and the three formats written from them."""

    name = ""  # how the Markdown title starts: "Table 3", "Motion table"
    label = ""  # LaTeX's \label
    columns: tuple[str, ...] = ()  # the printed header
    tabular = ""  # LaTeX's column types, one letter per column
    empty: str | None = None  # said in place of a table without rows (None: its notes are said)
    empty_in_latex = False  # LaTeX too says `empty` in place of an empty tabular

    # ----------------------------------------------------------- the parts: each table says its own

    def frame(self, model: Model) -> pd.DataFrame:
        raise NotImplementedError

    def caption(self, model: Model) -> str:
        raise NotImplementedError

    def notes(self, model: Model) -> list[str]:
        return []

    def blocks(self, model: Model) -> list[Block]:
        raise NotImplementedError

    # ------------------------------------------------- how the parts read: most tables keep these

    def title(self, model: Model) -> str:
        """Markdown's first line."""
        return f"**{self.name}.** {self.caption(model)}."

    def tex(self, text: str) -> str:
        return latex_text(text)

    def caption_tex(self, model: Model) -> str:
        return self.tex(self.caption(model))

    def notes_tex(self, model: Model) -> str:
        return r"\par ".join(self.tex(note) for note in self.notes(model))

    def latex_cells(self, texts: list[str]) -> list[str]:
        return [self.tex(text) for text in texts]

    # ------------------------------------------------------------------------------- the formats

    def render(self, fmt: str, model: Model) -> str:
        """The table as markdown, csv or latex."""
        check_format(fmt)
        return {"markdown": self.markdown, "csv": self.csv, "latex": self.latex}[fmt](model)

    def csv(self, model: Model) -> str:
        return self.frame(model).to_csv(index=False, lineterminator="\n")

    def markdown(self, model: Model) -> str:
        out = [self.title(model), ""]
        blocks = [block for block in self.blocks(model) if block.rows]
        if not blocks and self.empty is not None:
            return "\n".join([*out, self.empty]) + "\n"
        for block in blocks:
            if block.title is not None:
                shown = block.title.replace("*", r"\*")  # f* in a title would end its italics
                out += [f"*{shown}*", ""]
            rows = [[markdown_cell(text) for text in row] for row in block.rows]
            out += [*markdown_grid(list(self.columns), rows), ""]
        for i, note in enumerate(self.notes(model)):
            out += [""] * (i > 0) + [note.replace("#", r"\#")]  # a leading # would make a heading
        return "\n".join(out) + "\n"

    def latex(self, model: Model) -> str:
        out = float_head(self.caption_tex(model), self.label)
        blocks = self.blocks(model)
        if self.empty_in_latex and self.empty is not None and not any(block.rows for block in blocks):
            return "\n".join([*out, self.tex(self.empty), r"\end{table}"]) + "\n"
        out += [
            rf"\begin{{tabular}}{{{self.tabular}}}",
            r"\toprule",
            " & ".join(self.tex(column) for column in self.columns) + r" \\",
        ]
        for block in blocks:
            out.append(r"\midrule")
            if block.title is not None:
                title = rf"\textit{{{self.tex(block.title)}}}"
                out.append(rf"\multicolumn{{{len(self.columns)}}}{{l}}{{{title}}} \\")
            out += [" & ".join(self.latex_cells(row)) + r" \\" for row in block.rows]
        out += float_foot(self.notes_tex(model))
        return "\n".join(out) + "\n"


class RecordTable(TableSpec[Model]):
    """A table of one run's records, which the `table` command looks up by its key."""

    key = ""  # `table --table KEY`
    starts_refusal: str | None = None  # why `--starts best` does not go with it (None: it does)

    def build(self, records: list[RecordView], starts: str) -> Model:
        """The model of the records (read once, contradictions refused already)."""
        raise NotImplementedError
