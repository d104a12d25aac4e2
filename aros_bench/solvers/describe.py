"""A plugin's declared facts in words: its option table and status map as Markdown, rendered into
its module's docstring and by `aros-bench list solvers --format markdown`, from the same data its
code runs on (Option, OptionSpec, StatusMap), so that none is written twice."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

from .base import Solver, StatusMap
from .options import Option, OptionSpec

KIND_WORDS: dict[type | None, str] = {
    bool: "true/false",
    int: "integer",
    float: "number",
    str: "string",
    None: "any scalar",
}


def markdown_table(header: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A Markdown grid; a | inside a cell is escaped."""
    lines = [header, ["---"] * len(header), *rows]
    return "\n".join("| " + " | ".join(cell.replace("|", "\\|") for cell in line) + " |" for line in lines)


def shown(value: Any) -> str:
    """An option's value as a TOML scalar reads: 1e-8, 3000, true, "adaptive"."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float) and value and not 1e-3 <= abs(value) < 1e6:
        mantissa, exponent = f"{value:e}".split("e")
        return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return f'"{value}"'
    return str(value)


def range_text(option: Option) -> str:
    bounds = option.range
    if bounds is None:
        return ""
    low, high = bounds
    return f"≥ {low:g}" if high == math.inf else f"[{low:g}, {high:g}]"


def default_text(option: Option, spec: OptionSpec) -> str:
    if option.default is not None:
        return shown(option.default)
    return option.unset or (f"{spec.owner}'s own" if spec.owner else "—")


def option_table(spec: OptionSpec) -> str:
    """Every declared option (kind, default, range, what it does), then what any other key does and
    the keys the plugin refuses; "" for a plugin that takes no option at all."""
    native = any(option.native for option in spec.rows())
    header = ["option", "kind", "default", "range", *(["its own name"] if native else []), "what it does"]
    rows = []
    for option in spec.rows():
        name = [option.native or option.key] if native else []
        kind = KIND_WORDS.get(option.kind, option.kind.__name__ if option.kind else "")
        rows.append([option.key, kind, default_text(option, spec), range_text(option), *name, option.doc])
    gap = [""] if native else []
    if spec.others:
        own = f"{spec.owner}'s own" if spec.owner else "the solver's own"
        rows.append(["any other", "", own, "", *gap, spec.others])
    for key, why in spec.refused.items():
        said = why if why.startswith("refused") else f"refused: {why}"
        rows.append([key, "", "—", "", *gap, said])
    return markdown_table(header, rows) if rows else ""


def status_text(status: Any) -> str:
    if isinstance(status, range):
        return f"`{status.start}`–`{status.stop - 1}`"
    return f"`{status}`"


def status_table(status_map: StatusMap) -> str:
    """The map's rows, first match first, then what any other status gives, then its notes."""
    rows = [
        [", ".join(status_text(s) for s in row.statuses), str(row.claim), row.note] for row in status_map.rows
    ]
    rows.append(["anything else", str(status_map.otherwise), ""])
    text = markdown_table([status_map.of, "claim", "note"], rows)
    return "\n".join([text, "", *(f"- {note}" for note in status_map.notes)]).rstrip("\n")


def _grouped(plugins: Iterable[Solver], render: Any) -> list[tuple[list[str], str]]:
    """(plugin names, text) with plugins whose text is the same rendered once."""
    groups: dict[str, list[str]] = {}
    for plugin in plugins:
        text = render(plugin)
        if text:
            groups.setdefault(text, []).append(plugin.name)
    return [(names, text) for text, names in groups.items()]


def _named(names: list[str]) -> str:
    return ", ".join(f"`{name}`" for name in names)


def module_doc(doc: str | None, *plugins: Solver) -> str:
    """A plugin module's docstring with its plugins' option tables and status maps after it."""
    parts = [(doc or "").rstrip()]
    for names, text in _grouped(plugins, lambda p: option_table(p.options)):
        parts.append(f"Options of {_named(names)} (rendered from its declaration):\n\n{text}")
    for names, text in _grouped(plugins, lambda p: status_table(p.status_map) if p.status_map else ""):
        parts.append(f"Status map of {_named(names)} (rendered from its declaration):\n\n{text}")
    return "\n\n".join(parts) + "\n"


def facts_line(plugin: Solver) -> str:
    order = "after the declared rows" if plugin.table_order is None else str(plugin.table_order)
    packages = ", ".join(plugin.packages) or "none beyond the harness's"
    return (
        f"family {plugin.family} · table order {order} · paper's row {plugin.paper_row} · "
        f"packages recorded: {packages}"
    )


def plugin_markdown(plugin: Solver) -> str:
    """One plugin's section: its facts, its options, its status map."""
    parts = [f"## `{plugin.name}`", facts_line(plugin)]
    options = option_table(plugin.options)
    parts.append(f"Options:\n\n{options}" if options else "Options: none.")
    if plugin.status_map is not None:
        parts.append(f"Status map:\n\n{status_table(plugin.status_map)}")
    return "\n\n".join(parts)


def listing_markdown(listing: list[dict[str, Any]], columns: Sequence[str]) -> str:
    """The rows of a `list` command as a Markdown grid (None as an empty cell)."""
    cells = [["" if row[c] is None else str(row[c]) for c in columns] for row in listing]
    return markdown_table(columns, cells)


def solvers_markdown(listing: list[dict[str, Any]], plugins: list[Solver]) -> str:
    """`list solvers --format markdown`: the listing as a grid, then each plugin's section."""
    columns = ["name", "family", "available", "version", "reason"]
    sections = [listing_markdown(listing, columns), *(plugin_markdown(plugin) for plugin in plugins)]
    return "\n\n".join(sections) + "\n"
