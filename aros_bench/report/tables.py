"""The paper's Tables 1 and 2 (Costa e Silva et al. 2011) from a run's records.

Table 1 is Pa (part "a"): one row per solver, for each Pa problem (natural order: P1a, P2a, …) two
columns, Obj. and CPU(sec.), under a header carrying M ("P1a (M=45)"). Table 2 is Pb: one column per
(problem, Δ), problems in natural order and Δ descending (0.1, 0.05, 0.025), header
"P1b Δ=0.1 (M=579)", cells "Obj./CPU".

Layout decisions:
- Table 2 is split into halves of two problems each, as the paper does (P1b/P2b, then P3b/P4b; with
  other problems present, consecutive pairs of the problems present). In markdown each half is its own
  table (the solver rows repeated); in LaTeX the halves are stacked in one tabular, each under its own
  header rows, separated by a \\midrule, as in the paper. CSV has no halves (see below).
- Cells follow HARNESS.md: objective with 6 decimals, CPU = median of `cpu_s` over the repeats
  (3 decimals). optimal → "Obj./CPU"; a Pb optimal on its grid whose dense check is not collision-free
  (or missing) → "Obj./CPU°"; feasible, or time_limit with a feasible point (max_violation ≤ feas_tol,
  objective not null) → "Obj./CPU*"; local_infeasibility → "Obj./CPU#" (just "#" without an objective);
  every other failed status → "†"; absent (not_installed, skipped) or no record → "‡". In Table 1 the
  mark follows the Obj. value, and †, ‡ and a bare # sit in the Obj. column with CPU empty. A missing
  CPU next to an objective prints as ‡ (the paper's "CPU not reported").
- Repeats: the cell takes the status and objective of the first repeat (by `repeat`) with the best
  cell kind (optimal, optimal-but-colliding, feasible, #, †, ‡ — best first) and the median CPU over
  all repeats that report one.
- Bold: per column, the lowest objective among optimal cells (Pb: also collision-free); every cell
  within 1e-6 + 1e-6·|f| of it is bold too (the paper calls 4.579811 and 4.579814 "the same solution").
- starts="first" uses start 0 only. starts="best" shows each solver's best verified start per
  instance — best cell kind first, then lowest objective, then lowest start index — followed by
  "(k/n)": k of the solver's n starts (each start judged as above) are optimal (Pb: collision-free)
  within 1e-6 + 1e-6·|f*| of the best known f*, the lowest objective of any optimal (Pb: also
  collision-free) record of that instance, over all solvers, starts and repeats. In Table 1 the count
  follows the Obj. value. ‡ cells carry no count.
- Footnotes (markdown, LaTeX) explain the marks as the paper does; Table 1's leaves out °, which
  cannot occur for Pa. A line warns when any record behind the table ran under -j > 1.
- LaTeX is written here (booktabs \\toprule/\\midrule/\\bottomrule, one table float with one tabular
  per table; needs \\usepackage{booktabs}) rather than by pandas' Styler.to_latex, which needs jinja2:
  one code path, the same output everywhere, and the multi-row headers and halves the paper uses.
- CSV is for machines: one tidy line per (table, solver, problem, dt) cell with the columns
  CSV_COLUMNS — the shown objective at full precision, the median CPU, the mark, whether it is bold,
  the start shown, the repeats behind it and (starts="best") the start counts.

`cells()` gives that tidy frame and `table_frames()` the two tables as wide frames of plain cell text
(bold mask in `frame.attrs["bold"]`), for the report page.
"""

from __future__ import annotations

import math
import re
import statistics
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..verify import CLASS_OF, FEAS_TOL

SOLVER_ORDER = (
    "ipopt-lbfgs",
    "ipopt",
    "cyipopt",
    "snopt",
    "bonmin",
    "couenne",
    "uno-filtersqp",
    "nlopt-slsqp",
    "nlopt-auglag",
    "scipy-slsqp",
    "scipy-trust-constr",
    "scip",
)
FORMATS = ("markdown", "csv", "latex")
STARTS = ("first", "best")
TABLES = (1, 2)
CSV_COLUMNS = (
    "table",
    "solver",
    "problem",
    "dt",
    "M",
    "status",
    "objective",
    "cpu_s",
    "mark",
    "best",
    "start",
    "repeats",
    "starts_run",
    "starts_at_best",
)
TIE_ABS = 1e-6
TIE_REL = 1e-6
PER_HALF = 2  # Table 2: problems per half, as in the paper

# Cell kinds, best first.
OPTIMAL, COLLIDES, FEASIBLE, LOCAL_INFEASIBLE, FAILED, ABSENT = range(6)
MARKS = {OPTIMAL: "", COLLIDES: "°", FEASIBLE: "*", LOCAL_INFEASIBLE: "#", FAILED: "†", ABSENT: "‡"}
WITH_NUMBER = (OPTIMAL, COLLIDES, FEASIBLE, LOCAL_INFEASIBLE)

MARK_NOTES = (
    ("#", "converged to a point of local infeasibility"),
    ("*", "feasible, not converged"),
    ("°", "collides between grid points (dense check)"),
    ("†", "no feasible solution found"),
    ("‡", "not available here"),
)
DEFINITIONS = (
    "M - number of constraints; Obj. - objective function value; CPU - CPU time in seconds "
    "(median over repeats; solvers driven through Python callbacks include evaluation overhead)"
)


# --------------------------------------------------------------------------------------------- model


@dataclass(frozen=True)
class Column:
    table: int
    problem: str
    dt: float | None
    M: int | None

    def header(self, delta: str = "Δ") -> str:
        parts = [self.problem]
        if self.dt is not None:
            parts.append(f"{delta}={self.dt:g}")
        if self.M is not None:
            parts.append(f"(M={self.M})")
        return " ".join(parts)


@dataclass
class Cell:
    solver: str
    column: Column
    kind: int
    status: str | None  # of the repeat shown; None when there is no record
    objective: float | None  # the objective shown (None for †, ‡ and a bare #)
    cpu_s: float | None  # median over repeats
    start: int | None
    repeats: int
    starts_run: int | None = None
    starts_at_best: int | None = None
    best: bool = False

    @property
    def mark(self) -> str:
        return MARKS[self.kind]

    @property
    def has_number(self) -> bool:
        return self.kind in WITH_NUMBER and self.objective is not None

    @property
    def eligible(self) -> bool:
        """May be bold: optimal (Pb: collision-free) with an objective."""
        return self.kind == OPTIMAL and self.objective is not None


@dataclass
class Table:
    number: int
    starts: str
    solvers: list[str]
    columns: list[Column]
    cells: dict[tuple[str, Column], Cell]
    jobs: int  # the largest `jobs` among the records behind the table

    def cell(self, solver: str, column: Column) -> Cell:
        return self.cells[(solver, column)]


# ------------------------------------------------------------------------------------------- helpers


def _number(value) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _int(value, default: int = 0) -> int:
    try:
        return int(value)
    except (TypeError, ValueError):
        return default


def _tolerance(f: float) -> float:
    return TIE_ABS + TIE_REL * abs(f)


def _natural(text: str) -> list:
    return [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", text)]


def solver_order(solvers: Iterable[str]) -> list[str]:
    """The paper's row order for the solvers we know, then the others alphabetically."""
    rank = {name: i for i, name in enumerate(SOLVER_ORDER)}
    return sorted(set(solvers), key=lambda s: (rank.get(s, len(rank)), s))


def _instance(record: dict) -> tuple[str, str, float | None]:
    part = record.get("part")
    dt = _number(record.get("dt")) if part == "b" else None
    return part, str(record.get("problem")), None if dt is None else round(dt, 12)


def _feasible_point(record: dict) -> bool:
    violation = _number(record.get("max_violation"))
    tol = _number(record.get("feas_tol"))
    return (
        _number(record.get("objective")) is not None
        and violation is not None
        and violation <= (FEAS_TOL if tol is None else tol)
    )


def record_kind(record: dict) -> int:
    """The cell kind one record makes (HARNESS.md "Table cells")."""
    status = record.get("status")
    has_objective = _number(record.get("objective")) is not None
    if status == "optimal" and has_objective:
        if record.get("part") != "b" or record.get("collision_free") is True:
            return OPTIMAL
        return COLLIDES
    if (status == "feasible" and has_objective) or (status == "time_limit" and _feasible_point(record)):
        return FEASIBLE
    if status == "local_infeasibility":
        return LOCAL_INFEASIBLE
    if CLASS_OF.get(status) == "absent":
        return ABSENT
    return FAILED


def _aggregate(solver: str, column: Column, repeats: list[dict]) -> Cell:
    """One start's repeats → one cell: the first repeat of the best kind, the median CPU."""
    chosen = min(repeats, key=lambda r: (record_kind(r), _int(r.get("repeat"))))  # min is stable
    kind = record_kind(chosen)
    cpus = [c for c in (_number(r.get("cpu_s")) for r in repeats) if c is not None]
    return Cell(
        solver=solver,
        column=column,
        kind=kind,
        status=chosen.get("status"),
        objective=_number(chosen.get("objective")) if kind in WITH_NUMBER else None,
        cpu_s=statistics.median(cpus) if cpus else None,
        start=_int(chosen.get("start")),
        repeats=len(repeats),
    )


def _check(table: int | str | None, fmt: str, starts: str) -> int | None:
    if table is not None:
        try:
            table = int(table)
        except (TypeError, ValueError):
            table = 0
        if table not in TABLES:
            raise ValueError("table must be 1, 2 or None (both)")
    if fmt not in FORMATS:
        raise ValueError(f"unknown table format {fmt!r}: use one of {', '.join(FORMATS)}")
    if starts not in STARTS:
        raise ValueError(f"unknown starts {starts!r}: use first or best")
    return table


# ------------------------------------------------------------------------------------------ building


def distinguish_scenes(records: list[dict]) -> list[dict]:
    """Records whose problem name is shared by different scene files (e.g. a packaged P1 and a
    variant of it that keeps the name) get the file's name in their problem label, so they are
    never merged into one column."""
    files: dict[str, set] = defaultdict(set)
    for record in records:
        files[str(record.get("problem"))].add(record.get("scene_sha256"))
    shared = {name for name, digests in files.items() if len(digests) > 1}
    if not shared:
        return records
    relabelled = []
    for record in records:
        if record.get("problem") in shared:
            stem = Path(str(record.get("scene_file"))).name
            digest = str(record.get("scene_sha256"))[:8]
            record = {**record, "problem": f"{record['problem']} ({stem} {digest})"}
        relabelled.append(record)
    return relabelled


def build_tables(records: list[dict], starts: str = "first") -> dict[int, Table]:
    """Tables 1 and 2 as cells (see the module docstring for the rules)."""
    _check(None, "markdown", starts)
    records = distinguish_scenes(records)
    parts = {1: "a", 2: "b"}
    tables = {}
    for number, part in parts.items():
        chosen = [r for r in records if r.get("part") == part]
        if starts == "first":
            chosen = [r for r in chosen if _int(r.get("start")) == 0]
        tables[number] = _build(number, chosen, starts)
    return tables


def _build(number: int, records: list[dict], starts: str) -> Table:
    groups: dict[tuple, dict[int, list[dict]]] = defaultdict(lambda: defaultdict(list))
    ms: dict[tuple, Counter] = defaultdict(Counter)
    best_known: dict[tuple, float] = {}
    for record in records:
        instance = _instance(record)
        groups[(str(record.get("solver")), instance)][_int(record.get("start"))].append(record)
        m = record.get("M")
        if isinstance(m, int) and not isinstance(m, bool):
            ms[instance][m] += 1
        else:
            ms[instance].update(())
        if record_kind(record) == OPTIMAL:
            f = _number(record.get("objective"))
            best_known[instance] = min(f, best_known.get(instance, math.inf))

    def column_order(instance: tuple) -> tuple:
        _, problem, dt = instance
        return (_natural(problem), -(math.inf if dt is None else dt))

    instances = sorted(ms, key=column_order)
    columns = {
        inst: Column(number, inst[1], inst[2], ms[inst].most_common(1)[0][0] if ms[inst] else None)
        for inst in instances
    }
    solvers = solver_order(solver for solver, _ in groups)

    cells = {}
    for solver in solvers:
        for instance in instances:
            column = columns[instance]
            by_start = groups.get((solver, instance))
            if not by_start:
                cells[(solver, column)] = Cell(solver, column, ABSENT, None, None, None, None, 0)
                continue
            per_start = [_aggregate(solver, column, by_start[s]) for s in sorted(by_start)]
            cell = min(
                per_start,
                key=lambda c: (c.kind, math.inf if c.objective is None else c.objective, c.start),
            )
            if starts == "best":
                f_star = best_known.get(instance)
                cell.starts_run = len(per_start)
                cell.starts_at_best = sum(
                    c.eligible and f_star is not None and c.objective <= f_star + _tolerance(f_star)
                    for c in per_start
                )
            cells[(solver, column)] = cell

    for column in columns.values():
        values = [c.objective for (_, col), c in cells.items() if col == column and c.eligible]
        if values:
            low = min(values)
            for (_, col), c in cells.items():
                if col == column and c.eligible and c.objective <= low + _tolerance(low):
                    c.best = True

    jobs = max((_int(r.get("jobs"), 1) for r in records), default=1)
    return Table(number, starts, solvers, list(columns.values()), cells, jobs)


# ---------------------------------------------------------------------------------------- cell text


@dataclass(frozen=True)
class Style:
    bold: Callable[[str], str]
    mark: Callable[[str], str]  # a mark after a number
    symbol: Callable[[str], str]  # a mark standing alone
    text: Callable[[str], str]  # escape plain text


PLAIN = Style(bold=str, mark=str, symbol=str, text=str)
MARKDOWN = Style(bold=lambda s: f"**{s}**", mark=str, symbol=str, text=lambda s: s.replace("|", r"\|"))

_LATEX_MARK = {"": "", "°": r"$^{\circ}$", "*": r"$^{*}$", "#": r"$^{\#}$"}
_LATEX_SYMBOL = {"#": r"\#", "†": r"$\dagger$", "‡": r"$\ddagger$"}
_LATEX_SPECIAL = {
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


def _latex_escape(text: str) -> str:
    return "".join(_LATEX_SPECIAL.get(ch, ch) for ch in text)


LATEX = Style(
    bold=lambda s: rf"\textbf{{{s}}}",
    mark=lambda m: _LATEX_MARK[m],
    symbol=lambda m: _LATEX_SYMBOL[m],
    text=_latex_escape,
)


def _count(cell: Cell) -> str:
    if cell.starts_run is None or cell.kind == ABSENT:
        return ""
    return f" ({cell.starts_at_best}/{cell.starts_run})"


def _objective_text(cell: Cell, style: Style) -> str:
    value = f"{cell.objective:.6f}"
    return style.bold(value) if cell.best else value


def _cpu_text(cell: Cell, style: Style) -> str:
    return style.symbol("‡") if cell.cpu_s is None else f"{cell.cpu_s:.3f}"


def table1_texts(cell: Cell, style: Style = PLAIN) -> tuple[str, str]:
    """(Obj., CPU) texts of a Table 1 cell."""
    if not cell.has_number:
        return style.symbol(cell.mark) + _count(cell), ""
    obj = _objective_text(cell, style) + style.mark(cell.mark) + _count(cell)
    return obj, _cpu_text(cell, style)


def table2_text(cell: Cell, style: Style = PLAIN) -> str:
    """The text "Obj./CPU" of a Table 2 cell, the mark after the CPU as in the paper."""
    if not cell.has_number:
        return style.symbol(cell.mark) + _count(cell)
    return f"{_objective_text(cell, style)}/{_cpu_text(cell, style)}{style.mark(cell.mark)}{_count(cell)}"


# ------------------------------------------------------------------------------------------- captions


def _span(columns: list[Column]) -> str:
    problems = list(dict.fromkeys(c.problem for c in columns))
    if not problems:
        return ""
    return problems[0] if len(problems) == 1 else f"{problems[0]}–{problems[-1]}"


def caption(table: Table) -> str:
    scale = "small" if table.number == 1 else "large"
    span = _span(table.columns)
    which = "start 0" if table.starts == "first" else "each solver's best verified start"
    layout = ", cells Obj./CPU(sec.)" if table.number == 2 and table.columns else ""
    return f"Numerical results for the {scale}-scale problems {span}{layout} ({which})".replace("  ", " ")


def footnotes(table: Table) -> list[str]:
    """Plain-text footnote lines: the marks, the definitions, then what applies to this table."""
    marks = [(m, note) for m, note in MARK_NOTES if table.number == 2 or m != "°"]
    lines = ["; ".join(f"{m} {note}" for m, note in marks), DEFINITIONS]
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


def _markdown_grid(header: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(line[i]) for line in [header, *rows]) for i in range(len(header))]
    widths = [max(w, 3) for w in widths]

    def line(cells: list[str]) -> str:
        return "| " + " | ".join(c.ljust(w) for c, w in zip(cells, widths, strict=True)) + " |"

    rule = "| " + " | ".join(("-" * w if i == 0 else "-" * (w - 1) + ":") for i, w in enumerate(widths))
    return [line(header), rule + " |", *(line(r) for r in rows)]


def _markdown(table: Table) -> str:
    out = [f"**Table {table.number}.** {caption(table)}.", ""]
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
        out += _markdown_grid(header, rows)
    else:
        for i, half in enumerate(_halves(table.columns)):
            if i:
                out.append("")
            header = ["Solver", *(text(c.header()) for c in half)]
            rows = [
                [text(s), *(table2_text(table.cell(s, c), MARKDOWN) for c in half)] for s in table.solvers
            ]
            out += _markdown_grid(header, rows)
    for note in footnotes(table):
        # a paragraph each; a leading # would make a heading
        out += ["", note.replace("#", r"\#", 1) if note.startswith("#") else note]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------------------------- LaTeX


def _latex_header(column: Column) -> str:
    return _latex_escape(column.problem) + (f" ($M={column.M}$)" if column.M is not None else "")


def _latex_dt(column: Column) -> str:
    dt = rf"$\Delta={column.dt:g}$" if column.dt is not None else ""
    m = f"($M={column.M}$)" if column.M is not None else ""
    return " ".join(p for p in (dt, m) if p)


def _latex_row(cells: list[str]) -> str:
    return " & ".join(cells) + r" \\"


def _latex_note(line: str) -> str:
    for mark, latex in (("°", r"$^{\circ}$"), ("†", r"$\dagger$"), ("‡", r"$\ddagger$")):
        line = line.replace(mark, latex)
    line = line.replace("#", r"\#").replace("(k/n)", "($k/n$)").replace("M - ", "$M$ - ")
    line = line.replace("; * ", "; $^{*}$ ").replace("-j N > 1", r"\texttt{-j} $N>1$")
    return line.replace("-j ", r"\texttt{-j} ")


def _latex(table: Table) -> str:
    label = f"tab:aros-table{table.number}"
    out = [
        r"% requires \usepackage{booktabs}",
        r"\begin{table}[htbp]",
        r"\centering",
        rf"\caption{{{_latex_escape(caption(table)).replace('–', '--')}.}}",
        rf"\label{{{label}}}",
    ]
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
            row = [_latex_escape(solver)]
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
                spans.append(rf"\multicolumn{{{n}}}{{c}}{{{_latex_escape(problem)}}}")
                rules.append(rf"\cmidrule(lr){{{first}-{first + n - 1}}}")
                first += n
            out.append(_latex_row(["", *spans, *pad]))
            out.append("".join(rules))
            out.append(_latex_row(["", *(_latex_dt(c) for c in half), *pad]))
            out.append(_latex_row(["", *(["Obj./CPU (sec.)"] * len(half)), *pad]))
            out.append(r"\midrule")
            for solver in table.solvers:
                row = [_latex_escape(solver), *(table2_text(table.cell(solver, c), LATEX) for c in half)]
                out.append(_latex_row(row + pad))
    out += [r"\bottomrule", r"\end{tabular}", "", r"\smallskip", r"{\footnotesize"]
    out += [_latex_note(line) + r"\par" for line in footnotes(table)]
    out += ["}", r"\end{table}"]
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------- the API


def cells(records: list[dict], starts: str = "first", table: int | None = None) -> pd.DataFrame:
    """The tidy form: one row per (table, solver, problem, dt) cell, columns CSV_COLUMNS."""
    table = _check(table, "csv", starts)
    rows = []
    for number, built in build_tables(records, starts).items():
        if table is not None and number != table:
            continue
        for solver in built.solvers:
            for column in built.columns:
                cell = built.cell(solver, column)
                rows.append(
                    {
                        "table": number,
                        "solver": solver,
                        "problem": column.problem,
                        "dt": column.dt,
                        "M": column.M,
                        "status": cell.status,
                        "objective": cell.objective,
                        "cpu_s": cell.cpu_s,
                        "mark": cell.mark,
                        "best": cell.best,
                        "start": cell.start,
                        "repeats": cell.repeats,
                        "starts_run": cell.starts_run,
                        "starts_at_best": cell.starts_at_best,
                    }
                )
    frame = pd.DataFrame(rows, columns=list(CSV_COLUMNS))
    ints = {k: "Int64" for k in ("table", "M", "start", "repeats", "starts_run", "starts_at_best")}
    return frame.astype({**ints, "dt": "float64", "objective": "float64", "cpu_s": "float64", "best": bool})


def table_frames(records: list[dict], starts: str = "first") -> dict[str, pd.DataFrame]:
    """{"table1": …, "table2": …}: wide frames of plain cell text (marks, no bold markup), index =
    solver; Table 1 columns are (header, "Obj."|"CPU(sec.)") pairs, Table 2 columns the headers.
    `frame.attrs["bold"]` is a boolean frame of the same shape."""
    frames = {}
    for number, built in build_tables(records, starts).items():
        data, bold = {}, {}
        for column in built.columns:
            cs = [built.cell(s, column) for s in built.solvers]
            if number == 1:
                texts = [table1_texts(c) for c in cs]
                data[(column.header(), "Obj.")] = [t[0] for t in texts]
                data[(column.header(), "CPU(sec.)")] = [t[1] for t in texts]
                bold[(column.header(), "Obj.")] = [c.best for c in cs]
                bold[(column.header(), "CPU(sec.)")] = [False] * len(cs)
            else:
                data[column.header()] = [table2_text(c) for c in cs]
                bold[column.header()] = [c.best for c in cs]
        index = pd.Index(built.solvers, name="solver")
        frame = pd.DataFrame(data, index=index)
        mask = pd.DataFrame(bold, index=index, dtype=bool)
        if number == 1 and data:
            frame.columns = mask.columns = pd.MultiIndex.from_tuples(list(data))
        frame.attrs["bold"] = mask
        frames[f"table{number}"] = frame
    return frames


def render(
    records: list[dict], table: int | None = None, fmt: str = "markdown", starts: str = "first"
) -> str:
    """Table 1 and/or Table 2 (None = both, Table 1 first) as markdown, csv or latex."""
    table = _check(table, fmt, starts)
    if fmt == "csv":
        return cells(records, starts, table).to_csv(index=False, lineterminator="\n")
    built = build_tables(records, starts)
    numbers = TABLES if table is None else (table,)
    write = _markdown if fmt == "markdown" else _latex
    return "\n".join(write(built[n]) for n in numbers)
