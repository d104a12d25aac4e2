"""`aros-bench report RUN`: one Markdown page (and an HTML twin) for a paper appendix or a pull request.

The page holds, in this order (`write_report`, one helper per section):
1. what the run is (directory, records, run ids, machine, packages);
2. the paper's Tables 1–2 (`tables.render`, markdown, start 0, fixed grids, unperturbed), and for a
   run of the global rows (records of the poly form) the global table (`--table global`);
3. where each solver's CPU goes (`split`);
4. the Dolan–Moré performance profiles of CPU time and the relative-objective figure (`profiles`),
   over every (instance, start) pair of the run — instance = (problem, Δ, grid), fixed and adaptive
   grids alike, perturbed copies left out — with solved = optimal and, for Pb, collision-free;
5. the shifted geometric mean of CPU per solver over the common set (`sgm`);
6. Table 4 (`table4`: success over the K starts, stability over the P perturbed copies of start 0),
   when the run has more than one start or a perturbed copy;
7. Table 3 (Pb in continuous time), when the run has adaptive or certified records;
8. one motion per Pb instance of the run (`figures`: the scene in 3-D, the joint angles, the hand
   speed, the clearance margins over τ) for that instance's best optimal record — collision-free on
   the dense check first, then the lowest objective, then the tables' solver order; instances
   without an optimal record are listed as such — and a motion per problem for its best adaptive
   record (the instants it chose marked).

Files: the page `out_file` (default RUN/report.md), `out_file` with suffix .html, and the figures as PNG
and PDF in `<stem>-figures/` beside the page; the page links them by relative paths, so the page and
its folder can be moved together. The HTML is markdown-it-py's rendering of the page. Both pages
are written atomically.
About 1.5 s of plotting per Pb instance; `max_motions` limits how many are drawn.
"""

from __future__ import annotations

import html
import itertools
import os
from collections.abc import Callable
from pathlib import Path

from markdown_it import MarkdownIt

from ..errors import UserError
from ..judge.record_view import COLLIDES, OPTIMAL, Records, RecordView, grid_label, views
from ..store.files import write_text_atomic
from ..store.reading import read_run_records
from . import figures, profiles, sgm
from .cells import TIE_ABS, TIE_REL, highest_jobs, paper_records, solver_order
from .lookup import record_instance
from .margins_plot import margins_caption
from .pairs import unperturbed
from .split import cpu_split_markdown
from .stats import stats_rows
from .table4 import TABLE4, coin_flips
from .tables import render

# --------------------------------------------------------------------------------- records → motion


def best_motion_records(records: Records) -> dict[tuple[str, float | None], dict | None]:
    """Per Pb instance (problem, Δ): its best optimal record with a point, or None. Best = collision-
    free first, then the lowest objective; objectives within the tables' tie tolerance (1e-6 +
    1e-6·|f|) count as the same solution, and among those the tables' solver order, then the lowest
    start, decides (so ties do not go to whichever solver was a rounding error lower)."""
    records = views(records)
    rank = {s: i for i, s in enumerate(solver_order(r.solver for r in records))}
    groups: dict[tuple[str, float | None], list[tuple[float, RecordView]]] = {}
    for record in records:
        if record.dt is None:  # Pa
            continue
        problem, dt, _ = record.instance
        group = groups.setdefault((problem, dt), [])
        f = record.verifiable_objective
        if record.kind in (OPTIMAL, COLLIDES) and f is not None:  # optimal, with its point
            group.append((f, record))
    chosen: dict[tuple[str, float | None], dict | None] = {}
    for instance_key, group in groups.items():
        pool = [(f, r) for f, r in group if r.solved] or group  # collision-free first
        if not pool:
            chosen[instance_key] = None
            continue
        low = min(f for f, _ in pool)
        ties = [r for f, r in pool if f <= low + TIE_ABS + TIE_REL * abs(low)]
        chosen[instance_key] = min(ties, key=lambda r: (rank.get(r.solver, 99), r.start)).raw
    return chosen


# ------------------------------------------------------------------------------------------ writing


def _link(path: Path, page: Path) -> str:
    return Path(os.path.relpath(path, page.parent)).as_posix()


def _image(paths: list[Path], page: Path, alt: str) -> str:
    png, pdf = paths
    return f"![{alt}]({_link(png, page)})\n\n[PDF]({_link(pdf, page)})"


def _run_summary(run_dir: Path, records: list[RecordView]) -> list[str]:
    run_ids = sorted({str(r.get("run_id")) for r in records if r.get("run_id")})
    stamps = sorted(str(r.get("timestamp")) for r in records if r.get("timestamp"))
    jobs = highest_jobs(records)
    prov: dict = next((r.get("provenance") for r in reversed(records) if r.get("provenance")), {})
    packages = prov.get("packages") or {}
    versions = ", ".join(f"{k} {v}" for k, v in packages.items() if v)
    solvers = {}
    for r in records:
        if r.get("solver_version"):
            solvers[r.solver] = r.get("solver_version")
    lines = [
        f"- Run directory: `{run_dir}` — {len(records)} records"
        + (f", run ids {', '.join(run_ids[:3])}{' …' if len(run_ids) > 3 else ''}" if run_ids else ""),
    ]
    if stamps:
        lines.append(f"- Solved between {stamps[0]} and {stamps[-1]} (UTC), -j {jobs}")
    if prov:
        lines.append(
            f"- Machine: {prov.get('platform')}, {prov.get('cpu')}, Python {prov.get('python')}"
            + (f", git {str(prov['git_commit'])[:12]}" if prov.get("git_commit") else "")
        )
    if versions:
        lines.append(f"- Packages: {versions}")
    if solvers:
        lines.append("- Solvers: " + ", ".join(f"{s} {solvers[s]}" for s in solver_order(solvers)))
    return lines


MOTION_FIGURES = (
    ("scene", "scene in 3-D"),
    ("joints", "joint angles"),
    ("speed", "hand speed"),
    ("margins", "clearance margins over τ"),
)


def _motion_heading(record: dict) -> str:
    start = f", start {record['start']}" if record.get("start") else ""
    view = RecordView.of(record)
    rounds = f" ({record.get('rounds')} rounds)" if view.grid == "adaptive" else ""
    return f"{view.problem}, {grid_label(float(record['dt']), view.grid)}{rounds} — {view.solver}{start}"


def _motion_text(record: dict) -> str:
    where = record.get("dense_where") or {}
    margin = record.get("dense_min_margin")
    spot = (
        f"τ = {float(where['tau']):.3f}, sphere {where.get('sphere')} vs {where.get('object')}"
        if where.get("tau") is not None
        else "—"
    )
    if record.get("collision_free") is True:
        verdict = f"collision-free on the dense check (clearance 0; smallest margin {margin:.3f} at {spot})"
    elif margin is not None:
        verdict = f"**collides between grid points** (clearance 0; smallest margin {margin:.3f} at {spot})"
    else:
        verdict = "no dense check in the record"
    if record.get("certified") is not None:
        proven = "certified" if record["certified"] else "not certified"
        verdict += f"; {proven} in continuous time (the model's clearances)"
    cpu = record.get("cpu_s")
    cpu_text = f"{cpu:.3f} s" if isinstance(cpu, int | float) else "‡"
    return f"Objective {record['objective']:.6f}, CPU {cpu_text}; {verdict}."


NOT_DRAWN = "Not drawn (`report --no-figures`)."


def _cpu_section(records: Records) -> list[str]:
    return [
        "## Where the CPU goes",
        "",
        "CPU of the solver calls (`cpu_s`, as in the tables) split into the time inside our callbacks"
        " (or the solver's own statistic of it, `eval_s`) and the rest (`solver_s`), summed per solver;"
        " null for solvers that read a .nl file.",
        "",
        cpu_split_markdown(records),
        "",
    ]


def _profile_section(records: list[dict], folder: Path, page: Path) -> tuple[list[str], list[Path]]:
    """The performance profiles and the relative objectives over every (instance, start) pair."""
    profile = profiles.profile_figure(records, folder / "profile_cpu")
    objective = profiles.objective_figure(records, folder / "objective_relative")
    md = [
        "## Performance profiles of CPU time",
        "",
        _image(profile, page, "Performance profiles of CPU time"),
        "",
        profiles.profile_caption(records),
        "",
        "## Objective relative to the best",
        "",
        _image(objective, page, "Objective relative to the best per (instance, start) pair"),
        "",
        profiles.objective_caption(records),
        "",
    ]
    return md, profile + objective


def _sgm_section(records: list[dict]) -> list[str]:
    return ["## Shifted geometric mean of CPU time", "", sgm.render(records).rstrip(), ""]


def _verdict_section(records: list[dict]) -> list[str]:
    """Table 4, for a run with several starts or perturbed copies (with one start it says nothing)."""
    if not any(r.start > 0 or not r.unperturbed for r in views(records)):
        return []
    frame = stats_rows(records)  # once, for the table and its list of coin-flips
    flips = coin_flips(records, frame)
    said = (
        [f"Coin-flips ({len(flips)}): " + "; ".join(flips) + "."]
        if flips
        else ["No verdict with perturbed copies is a coin-flip."]
    )
    return [
        "## Table 4: how far the verdicts hold",
        "",
        TABLE4.markdown(frame).rstrip(),
        "",
        *said,
        "",
    ]


def write_report(
    run_dir: Path,
    out_file: Path | None = None,
    max_motions: int | None = None,
    draw: bool = True,
    keep: Callable[[list[dict]], list[dict]] = lambda records: records,
) -> list[Path]:
    """Write the report page of a run directory; returns every file written (page, HTML, figures).
    `draw=False` (--no-figures): the tables and text only, in a second instead of minutes."""
    run_dir = Path(run_dir)
    everything = keep(read_run_records(run_dir))  # `keep`: report --problem/--solver
    page = Path(out_file) if out_file is not None else run_dir / "report.md"
    if page.is_dir():
        raise UserError(f"--out {page} is a directory; give the page's file name")
    if page.suffix.lower() == ".html":
        raise UserError(f"--out {page}: give the Markdown page (.md); the HTML is written beside it")
    folder = page.parent / f"{page.stem}-figures"
    written: list[Path] = []
    records = paper_records(everything)  # Tables 1–2: fixed grids, unperturbed

    md = [f"# aros-bench report — {run_dir.name}", "", *_run_summary(run_dir, views(everything)), ""]
    md += ["## Tables 1–2", "", render(records, fmt="markdown").rstrip(), ""]
    if any(r.get("form") == "poly" for r in records):  # a run of the global rows (docs/global.md)
        md += ["## Global optima of Pa", "", render(records, table="global").rstrip(), ""]
    md += _cpu_section(records)
    if draw:
        profile_md, profile_files = _profile_section(everything, folder, page)
        md += profile_md
        written += profile_files
    else:
        md += ["## Performance profiles of CPU time", "", NOT_DRAWN, ""]
        max_motions = 0
    md += _sgm_section(everything)
    md += _verdict_section(everything)

    plain = unperturbed(everything)  # Table 3 and the motions: no perturbed copies of start 0
    continuous = [r for r in plain if r.grid == "adaptive" or r.certified is not None]
    if continuous:
        md += [
            "## Table 3: Pb in continuous time",
            "",
            "Fixed grids beside the adaptive exchange method (docs/continuous.md); the motions of the "
            "adaptive records are drawn below with the instants the method chose.",
            "",
            render(plain, table=3).rstrip(),
            "",
        ]

    chosen = best_motion_records(records)
    adaptive = best_motion_records([r for r in plain if r.grid == "adaptive"])
    chosen.update({(f"{k[0]} adaptive", k[1]): v for k, v in adaptive.items()})
    if chosen:
        md += [
            "## Motions (Pb)",
            "",
            "For each Pb instance, its best optimal record (collision-free on the dense check first, then "
            "the lowest objective): the scene in 3-D with the arm at τ = 0, ¼, ½, ¾, 1 and its body "
            "spheres at the closest approach, the joint angles, the hand speed (T = 1 s), and the "
            "clearance margins over τ with the model's clearances and with clearance 0.",
            "",
        ]
    drawn = 0
    for key in profiles.instance_order(chosen):
        record = chosen[key]
        label = f"{key[0]}, Δ = {key[1]:g}"
        if record is None:
            md += [f"### {label}", "", "No optimal record: nothing to draw.", ""]
            continue
        if max_motions is not None and drawn >= max_motions:
            why = NOT_DRAWN if not draw else f"Not drawn (the page draws at most {max_motions} motions)."
            md += [f"### {label}", "", why, ""]
            continue
        try:
            instance, theta_b = record_instance(record)
        except UserError as exc:
            md += [f"### {label}", "", f"Not drawn: {exc}.", ""]
            continue
        solver = str(record["solver"]) + (f"-start{record['start']}" if record.get("start") else "")
        grid = "adaptive_" if RecordView.of(record).grid == "adaptive" else ""
        paths = figures.motion_figures(
            instance,
            theta_b,
            solver + (" (adaptive grid)" if grid else ""),
            folder,
            stem=figures.figure_stem(instance, grid + solver),
            working=record.get("working_set"),
        )
        drawn += 1
        md += [f"### {_motion_heading(record)}", "", _motion_text(record), ""]
        for kind, alt in MOTION_FIGURES:
            md += [_image(paths[kind], page, f"{label}: {alt}"), ""]
            written += paths[kind]
        md += [margins_caption(instance), ""]

    first = next((i for i, line in enumerate(md) if line.startswith("## ")), len(md))
    md[first:first] = _contents(md)  # after the title and the run summary
    text = "\n".join(md).rstrip() + "\n"
    write_text_atomic(page, text)
    html_page = page.with_suffix(".html")
    write_text_atomic(html_page, markdown_to_html(text, title=f"aros-bench report — {run_dir.name}"))
    return [page, html_page, *written]


# --------------------------------------------------------------------------------------------- HTML

_STYLE = """body{font-family:sans-serif;max-width:72rem;margin:2rem auto;padding:0 1rem;line-height:1.4}
table{border-collapse:collapse;margin:1rem 0;font-size:0.85rem}
td,th{border:1px solid #ccc;padding:0.2rem 0.5rem}
img{max-width:100%;height:auto;border:1px solid #eee}
code{background:#f4f4f4;padding:0 0.2rem}"""
_MARKDOWN = MarkdownIt("commonmark", {"html": False}).enable("table")


def heading_slug(title: str) -> str:
    """The anchor GitHub gives a heading (lower case, punctuation dropped, spaces to hyphens), which
    the HTML page gives its h2 too, so the contents' links work in both."""
    kept = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -_")
    return kept.replace(" ", "-")


def _contents(md: list[str]) -> list[str]:
    """A linked list of the page's sections: the page runs to tens of thousands of pixels."""
    titles = [line[3:] for line in md if line.startswith("## ")]
    return ["**Contents:** " + " · ".join(f"[{t}](#{heading_slug(t)})" for t in titles), ""] if titles else []


def markdown_to_html(text: str, title: str = "aros-bench report") -> str:
    """A standalone HTML page of the Markdown (CommonMark with pipe tables, by markdown-it-py); each
    h2 has the id its contents link names."""
    tokens = _MARKDOWN.parse(text)
    for opening, inline in itertools.pairwise(tokens):
        if opening.type == "heading_open" and opening.tag == "h2":
            opening.attrSet("id", heading_slug(inline.content))
    return "\n".join(
        [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{html.escape(title)}</title>",
            f"<style>{_STYLE}</style></head><body>",
            _MARKDOWN.renderer.render(tokens, _MARKDOWN.options, {}).rstrip(),
            "</body></html>",
            "",
        ]
    )
