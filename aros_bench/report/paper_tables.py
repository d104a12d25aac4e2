"""The paper's Tables 1 and 2 (Costa e Silva et al. 2011) as Markdown, LaTeX or CSV, from the
cells of report/cells.py.

Layout decisions:
- Headers carry M ("P1a (M=45)", "P1b Δ=0.1 (M=579)"); Table 1 has two columns per problem, Obj.
  and CPU(sec.); Table 2 cells read "Obj./CPU". Objective with 6 decimals, CPU with 3.
- Table 2 is split into halves of two problems each, as the paper does (P1b/P2b, then P3b/P4b; with
  other problems present, consecutive pairs of the problems present). In markdown each half is its own
  table (the solver rows repeated); in LaTeX the halves are stacked in one tabular, each under its own
  header rows, separated by a \\midrule, as in the paper. CSV has no halves: it is `cells()`.
- Marks: in Table 1 the mark follows the Obj. value, and †, ‡ and a bare # sit in the Obj. column with
  the CPU empty (format.EMPTY, —); in Table 2 the mark follows the CPU, as in the paper. A missing CPU
  next to an objective prints as ‡ (the paper's "CPU not reported"). starts="best" adds "(k/n)" after
  the value. A coin-flip's ? (a run with perturbed copies whose start-0 verdict they do not share, by
  Table 4's rule) comes last, after the other marks; the legend explains it only when a cell has it.
- Footnotes (markdown, LaTeX) explain the marks as the paper does; Table 1's leaves out °, which
  cannot occur for Pa. A line warns when any record behind the table ran under -j > 1. Records of
  several robots make a table each, ARoS's first, its LaTeX label suffixed -<robot> (issue 26).
- LaTeX is written here (booktabs \\toprule/\\midrule/\\bottomrule, one table float with one tabular
  per table; needs \\usepackage{booktabs}) rather than by pandas' Styler.to_latex, which needs jinja2:
  one code path, the same output everywhere, and the multi-row headers and halves the paper uses.
- The specs (report/spec.py): `TABLE_1`, `TABLE_2`, and `TABLES_1_2`, both (those with records,
  Table 1 first; CSV: the cells of both). Their model is the records with the starts shown and the
  coin-flips; the cells are built once, when a format first needs them. Their two header rows and
  halves are not a grid of blocks, so they write their own Markdown and LaTeX.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from ..judge.record_view import RecordView
from .cells import (
    ABSENT,
    COIN_FLIP_MARK,
    Cell,
    CellGrid,
    CellId,
    Column,
    build_tables,
    cells,
    check_request,
)
from .format import EMPTY, float_head, latex_escape, latex_mark, latex_symbol, latex_text, markdown_grid
from .global_table import proof_note, proofs
from .robots_table import by_robot
from .spec import RecordTable
from .table4 import coin_flip_cells

if TYPE_CHECKING:
    import pandas as pd

PER_HALF = 2  # Table 2: problems per half, as in the paper
MARK_NOTES = (
    ("#", "converged to a point of local infeasibility"),
    ("*", "feasible, not converged"),
    ("°", "collides between grid points (dense check)"),
    ("†", "no feasible solution found"),
    ("‡", "not available here"),
)
COIN_FLIP_NOTE = (
    f"{COIN_FLIP_MARK} coin-flip: fewer than 7/8 of the perturbed copies of start 0 (±1e-7 rad) "
    "reach its verdict (Table 4: aros-bench table RUN --table stats)"
)
DEFINITIONS = (
    "M - number of constraints; Obj. - objective function value; CPU - CPU time in seconds "
    "(median over repeats; solvers driven through Python callbacks include evaluation overhead)"
)


# ---------------------------------------------------------------------------------------- cell text


@dataclass(frozen=True)
class Style:
    bold: Callable[[str], str]
    mark: Callable[[str], str]  # a mark after a number
    symbol: Callable[[str], str]  # a mark standing alone
    text: Callable[[str], str]  # escape plain text
    empty: str = EMPTY  # a cell with nothing to show


PLAIN = Style(bold=str, mark=str, symbol=str, text=str)
MARKDOWN = Style(bold=lambda s: f"**{s}**", mark=str, symbol=str, text=lambda s: s.replace("|", r"\|"))

LATEX = Style(
    bold=lambda s: rf"\textbf{{{s}}}",
    mark=latex_mark,
    symbol=latex_symbol,
    text=latex_escape,
    empty=latex_text(EMPTY),
)


def _count(cell: Cell, style: Style) -> str:
    """The coin-flip mark and, starts="best", the start count."""
    flip = style.mark(COIN_FLIP_MARK) if cell.coin_flip else ""
    if cell.starts_run is None or cell.kind == ABSENT:
        return flip
    return f"{flip} ({cell.starts_at_best}/{cell.starts_run})"


def _objective_text(cell: Cell, style: Style) -> str:
    value = f"{cell.objective:.6f}"
    return style.bold(value) if cell.best else value


def _cpu_text(cell: Cell, style: Style) -> str:
    return style.symbol("‡") if cell.cpu_s is None else f"{cell.cpu_s:.3f}"


def table1_texts(cell: Cell, style: Style = PLAIN) -> tuple[str, str]:
    """(Obj., CPU) texts of a Table 1 cell."""
    if not cell.has_number:
        return style.symbol(cell.mark) + _count(cell, style), style.empty
    obj = _objective_text(cell, style) + style.mark(cell.mark) + _count(cell, style)
    return obj, _cpu_text(cell, style)


def table2_text(cell: Cell, style: Style = PLAIN) -> str:
    """The text "Obj./CPU" of a Table 2 cell, the mark after the CPU as in the paper."""
    if not cell.has_number:
        return style.symbol(cell.mark) + _count(cell, style)
    return (
        f"{_objective_text(cell, style)}/{_cpu_text(cell, style)}{style.mark(cell.mark)}{_count(cell, style)}"
    )


# ------------------------------------------------------------------------------------------- captions


def _span(columns: list[Column]) -> str:
    problems = list(dict.fromkeys(c.problem for c in columns))
    if not problems:
        return ""
    return problems[0] if len(problems) == 1 else f"{problems[0]}–{problems[-1]}"


def caption(table: CellGrid) -> str:
    scale = "small" if table.number == 1 else "large"
    span = _span(table.columns)
    which = "start 0" if table.starts == "first" else "each solver's best verified start"
    layout = ", cells Obj./CPU(sec.)" if table.number == 2 and table.columns else ""
    # ARoS's tables read as they always did; another robot is named (issue 26)
    robot = "" if table.robots == ("aros",) else f" on {', '.join(table.robots)}"
    return f"Numerical results for the {scale}-scale problems {span}{robot}{layout} ({which})".replace(
        "  ", " "
    )


def footnotes(table: CellGrid) -> list[str]:
    """Plain-text footnote lines: the marks, the definitions, then what applies to this table."""
    marks = [(m, note) for m, note in MARK_NOTES if table.number == 2 or m != "°"]
    lines = ["; ".join(f"{m} {note}" for m, note in marks), DEFINITIONS]
    if any(cell.coin_flip for cell in table.cells.values()):
        lines.insert(1, COIN_FLIP_NOTE)
    extra = ["bold - best objective in the column among optimal runs"]
    if table.number == 2:
        extra[0] += " that are collision-free on the dense check"
    if table.starts == "best":
        extra.append(
            "(k/n) - k of the solver's n starts reached the best known objective "
            "(lowest optimal"
            + (", collision-free" if table.number == 2 else "")
            + " objective over all solvers and starts)"
        )
    if table.jobs > 1:
        extra.append(f"timings under -j N > 1 are not comparable (these records: -j {table.jobs})")
    lines.append("; ".join(extra))
    return lines


def _halves(columns: list[Column]) -> list[list[Column]]:
    problems = list(dict.fromkeys(c.problem for c in columns))
    chunks = [problems[i : i + PER_HALF] for i in range(0, len(problems), PER_HALF)]
    return [[c for c in columns if c.problem in chunk] for chunk in chunks] or [[]]


# ------------------------------------------------------------------------------------------ markdown


def _markdown(table: CellGrid, title: str, notes: list[str]) -> str:
    out = [title, ""]
    if not table.columns:
        out.append(f"No {'Pa' if table.number == 1 else 'Pb'} records.")
        return "\n".join(out) + "\n"
    text = MARKDOWN.text
    if table.number == 1:
        header = ["Solver"]
        sub = [""]
        for column in table.columns:
            header += [text(column.header()), ""]
            sub += ["Obj.", "CPU(sec.)"]
        rows = [sub]
        for solver in table.solvers:
            row = [text(solver)]
            for column in table.columns:
                row += list(table1_texts(table.cell(solver, column), MARKDOWN))
            rows.append(row)
        out += markdown_grid(header, rows)
    else:
        for i, half in enumerate(_halves(table.columns)):
            if i:
                out.append("")
            header = ["Solver", *(text(c.header()) for c in half)]
            rows = [
                [text(s), *(table2_text(table.cell(s, c), MARKDOWN) for c in half)] for s in table.solvers
            ]
            out += markdown_grid(header, rows)
    for note in notes:
        # a paragraph each; a leading # would make a heading
        out += ["", note.replace("#", r"\#", 1) if note.startswith("#") else note]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------- LaTeX


def _latex_header(column: Column) -> str:
    return latex_escape(column.problem) + (f" ($M={column.M}$)" if column.M is not None else "")


def _latex_dt(column: Column) -> str:
    dt = rf"$\Delta={column.dt:g}$" if column.dt is not None else ""
    m = f"($M={column.M}$)" if column.M is not None else ""
    return " ".join(p for p in (dt, m) if p)


def _latex_row(cells: list[str]) -> str:
    return " & ".join(cells) + r" \\"


def _latex_note(line: str) -> str:
    for mark, latex in (("°", r"$^{\circ}$"), ("†", r"$\dagger$"), ("‡", r"$\ddagger$")):
        line = line.replace(mark, latex)
    line = line.replace("±1e-7", r"$\pm 10^{-7}$").replace(f"{COIN_FLIP_MARK} coin-flip", r"$^{?}$ coin-flip")
    line = line.replace("#", r"\#").replace("(k/n)", "($k/n$)").replace("M - ", "$M$ - ")
    line = line.replace("; * ", "; $^{*}$ ").replace("-j N > 1", r"\texttt{-j} $N>1$")
    return line.replace("-j ", r"\texttt{-j} ")


def _latex(table: CellGrid, caption_tex: str, label: str, notes: list[str]) -> str:
    out = float_head(caption_tex, label)
    if not table.columns:
        out += [rf"No {'Pa' if table.number == 1 else 'Pb'} records.", r"\end{table}"]
        return "\n".join(out) + "\n"
    if table.number == 1:
        width = 2 * len(table.columns)
        out += [rf"\begin{{tabular}}{{l{'r' * width}}}", r"\toprule"]
        out.append(
            _latex_row(["", *(rf"\multicolumn{{2}}{{c}}{{{_latex_header(c)}}}" for c in table.columns)])
        )
        out.append("".join(rf"\cmidrule(lr){{{2 + 2 * i}-{3 + 2 * i}}}" for i in range(len(table.columns))))
        out.append(_latex_row(["", *(["Obj.", "CPU(sec.)"] * len(table.columns))]))
        out.append(r"\midrule")
        for solver in table.solvers:
            row = [latex_escape(solver)]
            for column in table.columns:
                row += list(table1_texts(table.cell(solver, column), LATEX))
            out.append(_latex_row(row))
    else:
        halves = _halves(table.columns)
        width = max(len(h) for h in halves)
        out += [rf"\begin{{tabular}}{{l{'r' * width}}}", r"\toprule"]
        for i, half in enumerate(halves):
            if i:
                out.append(r"\midrule")
            pad = [""] * (width - len(half))
            problems = list(dict.fromkeys(c.problem for c in half))
            spans, rules, first = [], [], 2
            for problem in problems:
                n = sum(c.problem == problem for c in half)
                spans.append(rf"\multicolumn{{{n}}}{{c}}{{{latex_escape(problem)}}}")
                rules.append(rf"\cmidrule(lr){{{first}-{first + n - 1}}}")
                first += n
            out.append(_latex_row(["", *spans, *pad]))
            out.append("".join(rules))
            out.append(_latex_row(["", *(_latex_dt(c) for c in half), *pad]))
            out.append(_latex_row(["", *(["Obj./CPU (sec.)"] * len(half)), *pad]))
            out.append(r"\midrule")
            for solver in table.solvers:
                row = [latex_escape(solver), *(table2_text(table.cell(solver, c), LATEX) for c in half)]
                out.append(_latex_row(row + pad))
    out += [r"\bottomrule", r"\end{tabular}", "", r"\smallskip", r"{\footnotesize"]
    out += [_latex_note(line) + r"\par" for line in notes]
    out += ["}", r"\end{table}"]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------- specs


@dataclass(frozen=True)
class PaperModel:
    """What Tables 1–2 are made of: the records, the starts shown and the cells that are coin-flips."""

    records: list[RecordView]
    starts: str
    flips: frozenset[CellId]

    @cached_property
    def tables(self) -> dict[int, CellGrid]:
        return build_tables(self.records, self.starts, self.flips)

    @cached_property
    def by_robot(self) -> list[tuple[list[RecordView], dict[int, CellGrid]]]:
        """(records, tables) per robot, ARoS first: no robot's column ranked against another's."""
        groups = by_robot(self.records)
        if len(groups) < 2:
            return [(self.records, self.tables)]
        return [(mine, build_tables(mine, self.starts, self.flips)) for mine in groups.values()]


def paper_model(records: list[RecordView], starts: str) -> PaperModel:
    check_request(None, starts)
    return PaperModel(records, starts, coin_flip_cells(records))


class PaperTableSpec(RecordTable[PaperModel]):
    """Table 1 (Pa) or Table 2 (Pb) of the paper."""

    def __init__(self, number: int) -> None:
        self.number = number
        self.key = str(number)
        self.name = f"Table {number}"
        self.label = f"tab:aros-table{number}"

    def build(self, records: list[RecordView], starts: str) -> PaperModel:
        return paper_model(records, starts)

    def frame(self, model: PaperModel) -> pd.DataFrame:
        return cells(model.records, model.starts, self.number, model.flips)

    def caption(self, model: PaperModel) -> str:
        return caption(model.tables[self.number])

    def notes(self, model: PaperModel) -> list[str]:
        return self._notes(model.records, model.tables[self.number])

    def _notes(self, records: list[RecordView], table: CellGrid) -> list[str]:
        lines = footnotes(table)
        proven = proof_note(proofs(records)) if self.number == 1 else None
        return [*lines, proven] if proven else lines

    def _shown(self, model: PaperModel) -> list[tuple[list[RecordView], CellGrid]]:
        """The table of each robot that has columns in it (every robot's, when none has)."""
        grids = [(records, tables[self.number]) for records, tables in model.by_robot]
        return [(records, grid) for records, grid in grids if grid.columns] or grids[:1]

    def markdown(self, model: PaperModel) -> str:
        return "\n".join(
            _markdown(grid, f"**{self.name}.** {caption(grid)}.", self._notes(records, grid))
            for records, grid in self._shown(model)
        )

    def latex(self, model: PaperModel) -> str:
        several = len(model.by_robot) > 1  # a label each: tab:aros-table1-panda
        shown = self._shown(model)
        labels = [f"{self.label}-{grid.robots[0]}" if several else self.label for _, grid in shown]
        parts = zip(shown, labels, strict=True)
        return "\n".join(_latex(g, _tex(caption(g)), label, self._notes(r, g)) for (r, g), label in parts)


def _tex(text: str) -> str:
    return latex_escape(text).replace("–", "--")


TABLE_1 = PaperTableSpec(1)
TABLE_2 = PaperTableSpec(2)


class PaperTablesSpec(RecordTable[PaperModel]):
    """Tables 1 and 2: those that have records (Table 1 first), or both when neither has; CSV has
    the cells of both."""

    key = "1-2"
    parts = (TABLE_1, TABLE_2)

    def build(self, records: list[RecordView], starts: str) -> PaperModel:
        return paper_model(records, starts)

    def shown(self, model: PaperModel) -> tuple[PaperTableSpec, ...]:
        return tuple(part for part in self.parts if model.tables[part.number].columns) or self.parts

    def frame(self, model: PaperModel) -> pd.DataFrame:
        return cells(model.records, model.starts, None, model.flips)

    def markdown(self, model: PaperModel) -> str:
        return "\n".join(part.markdown(model) for part in self.shown(model))

    def latex(self, model: PaperModel) -> str:
        return "\n".join(part.latex(model) for part in self.shown(model))


TABLES_1_2 = PaperTablesSpec()
