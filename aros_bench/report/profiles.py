"""Dolan–Moré performance profiles of CPU time, and each solver's objective relative to the best.

Dolan & Moré (2002), "Benchmarking optimization software with performance profiles": for instance p
and solver s with time t_{p,s} (∞ when s did not solve p), the ratio r_{p,s} = t_{p,s} / min_s t_{p,s};
the profile ρ_s(τ) = |{p : r_{p,s} ≤ τ}| / n_p is the share of all n_p instances that s solved within a
factor τ of the fastest solver. ρ_s(1) = how often s was the fastest, ρ_s(∞) = how often it solved at
all. An instance nobody solved stays in n_p (no solver gets it at any τ).

Decisions, from records (`performance_times`, `relative_objectives`):
- An instance is (problem, Δ): P1a … P4a (Δ = None) and every Pb at each Δ of the run, all together.
- The numbers are the cells of Tables 1–2 (`tables.cells`, start 0): the status of the repeat shown
  and the median `cpu_s` over the repeats — the figures and the tables cannot disagree.
- Solved = status `optimal` (verified convergence and feasibility on the model's own rows). Every
  other status counts as ∞ (not solved), a `feasible` point too.
- A Pb that is optimal on its grid but collides between grid points (the tables' °) counts as solved
  by default (`count_colliding=True`): the paper's status is the solver's claim on the grid, and its
  Table 2 reports such runs as solutions (its footnote 4). `count_colliding=False` treats them as ∞.
  The figure captions say which rule was used.
- Times are floored at TIME_FLOOR_S (1 µs, below the CPU clock's resolution) so that a time of 0
  does not divide by zero.
- Relative objective = f / f_best per instance, f_best = the lowest objective among the solved cells
  of that instance (same rule for ° as above); f_best is floored at OBJECTIVE_FLOOR.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..harness.status import Status
from ..store.records import number_or_none
from .cells import cells, highest_jobs, solver_order
from .figures import save

TIME_FLOOR_S = 1e-6
OBJECTIVE_FLOOR = 1e-12
InstanceKey = tuple[str, float | None]  # (problem, Δ); Δ None for Pa
MARKERS = ("o", "s", "^", "D", "v", "P", "X", "<", ">", "h", "*", "p")
LINESTYLES = ("-", "--", "-.", ":")
EXTRA_COLOURS = ("#000000", "#8c8c00")


# ------------------------------------------------------------------------------------- the numbers


def performance_profile(
    times: Mapping[str, Mapping[Any, float | None]],
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Dolan–Moré profiles. `times[solver][instance]` = CPU time, ∞ (or None, NaN, a negative or a
    missing entry) when the solver did not solve the instance. Returns (taus, {solver: fractions}):
    taus = the sorted distinct finite ratios (always including 1), fractions[k] = ρ_s(taus[k]); the
    profile is a right-continuous step function between them."""
    solvers = list(times)
    instances = list(dict.fromkeys(p for per in times.values() for p in per))
    table = np.full((len(instances), len(solvers)), np.inf)
    for j, solver in enumerate(solvers):
        for i, p in enumerate(instances):
            value = times[solver].get(p)
            if value is None or isinstance(value, bool):
                continue
            value = float(value)
            if math.isfinite(value) and value >= 0:
                table[i, j] = max(value, TIME_FLOOR_S)
    best = table.min(axis=1, initial=np.inf) if solvers else np.full(len(instances), np.inf)
    with np.errstate(invalid="ignore"):
        ratios = np.where(np.isfinite(best)[:, None], table / best[:, None], np.inf)
    finite = ratios[np.isfinite(ratios)]
    taus = np.unique(np.concatenate([[1.0], finite]))
    n = len(instances)
    fractions = {
        solver: (
            (ratios[:, j][:, None] <= taus[None, :]).sum(axis=0) / n if n else np.zeros(taus.size)
        ).astype(float)
        for j, solver in enumerate(solvers)
    }
    return taus, fractions


def _instances(frame) -> list[InstanceKey]:
    keys = []
    for _, row in frame.iterrows():
        keys.append((str(row["problem"]), number_or_none(row["dt"])))
    return keys


def _solved(row, count_colliding: bool) -> bool:
    if row["status"] != Status.OPTIMAL or number_or_none(row["objective"]) is None:
        return False
    return count_colliding or row["mark"] != "°"


def instance_order(instances) -> list[InstanceKey]:
    """Pa first, then Pb; problems in natural order; Δ descending (the tables' order)."""

    def key(p: InstanceKey):
        problem, dt = p
        digits = "".join(ch for ch in problem if ch.isdigit())
        return (dt is not None, problem[-1], int(digits or 0), problem, -(dt or 0.0))

    return sorted(set(instances), key=key)


def instance_label(p: InstanceKey, sep: str = " ") -> str:
    problem, dt = p
    return problem if dt is None else f"{problem}{sep}Δ={dt:g}"


def performance_times(
    records: list[dict], count_colliding: bool = True
) -> dict[str, dict[InstanceKey, float]]:
    """{solver: {(problem, Δ): cpu_s or ∞}} over every instance of the records (start 0)."""
    frame = cells(records)
    times: dict[str, dict[InstanceKey, float]] = {}
    for (_, row), p in zip(frame.iterrows(), _instances(frame), strict=True):
        cpu = row["cpu_s"]
        ok = _solved(row, count_colliding) and number_or_none(cpu) is not None
        times.setdefault(str(row["solver"]), {})[p] = float(cpu) if ok else math.inf
    return times


def relative_objectives(
    records: list[dict], count_colliding: bool = True
) -> tuple[dict[InstanceKey, float], dict[str, dict[InstanceKey, tuple[float, bool]]]]:
    """({instance: f_best}, {solver: {instance: (f / f_best, collides)}}) over the solved cells;
    `collides` = optimal on the grid, not collision-free on the dense check (°)."""
    frame = cells(records)
    solved = []
    for (_, row), p in zip(frame.iterrows(), _instances(frame), strict=True):
        if _solved(row, count_colliding):
            solved.append((str(row["solver"]), p, float(row["objective"]), row["mark"] == "°"))
    best: dict[InstanceKey, float] = {}
    for _, p, f, _ in solved:
        best[p] = min(f, best.get(p, math.inf))
    relative: dict[str, dict[InstanceKey, tuple[float, bool]]] = {}
    for solver, p, f, collides in solved:
        relative.setdefault(solver, {})[p] = (f / max(best[p], OBJECTIVE_FLOOR), collides)
    return best, relative


# ------------------------------------------------------------------------------------------ styling


def solver_style(solver: str, solvers: list[str]) -> dict:
    """Colour, marker and line style of a solver, by its place among `solvers` in the tables' row
    order (so the two figures of a report draw each solver the same way): tab10, then black and
    olive for an eleventh and twelfth (tab20 would put two near-identical hues side by side)."""
    order = solver_order([*solvers, solver])
    k = order.index(solver)
    colours = (*matplotlib.colormaps["tab10"](range(10)), *EXTRA_COLOURS)
    return {
        "color": colours[k % len(colours)],
        "marker": MARKERS[k % len(MARKERS)],
        "linestyle": LINESTYLES[k % len(LINESTYLES)],
    }


def colliding_rule(count_colliding: bool) -> str:
    if count_colliding:
        return (
            "a Pb run that is optimal on its grid but collides between grid points (°) counts as solved, "
            "as the paper's status does"
        )
    return "a Pb run that collides between grid points (°) counts as not solved"


def profile_caption(records: list[dict], count_colliding: bool = True) -> str:
    n = len({p for per in performance_times(records, count_colliding).values() for p in per})
    text = (
        f"Dolan–Moré performance profiles of CPU time over {n} problem instances (problem, Δ), start 0: "
        "ρ_s(τ) is the share of the instances that solver s solved within a factor τ of the fastest "
        "solver on that instance; left end = how often s was fastest, right end = how often it solved "
        "at all. Solved = status optimal (verified); any other status counts as ∞; "
        f"{colliding_rule(count_colliding)}."
    )
    jobs = highest_jobs(records)
    if jobs > 1:
        text += f" Timings under -j N > 1 are not comparable (these records: -j {jobs})."
    return text


def objective_caption(count_colliding: bool = True) -> str:
    text = (
        "Objective of each solver relative to the best solved objective of the instance, f / f_best "
        "(log scale; 1 = the best known here), start 0; f_best is printed under each instance. Only "
        f"solved runs (status optimal) are shown; {colliding_rule(count_colliding)}."
    )
    if count_colliding:
        text += " Runs that collide between grid points (°) are drawn hollow."
    return text


# ------------------------------------------------------------------------------------------ figures


def profile_figure(records: list[dict], stem: Path, count_colliding: bool = True) -> list[Path]:
    """The performance profiles as one figure; returns [png, pdf]."""
    times = performance_times(records, count_colliding)
    taus, fractions = performance_profile(times)
    solvers = solver_order(times)
    n = len({p for per in times.values() for p in per})
    top = float(taus[-1]) if taus[-1] > 1.0 else 2.0
    right = top * 1.6
    fig = Figure(figsize=(10.0, 5.6))
    ax = fig.subplots()
    for solver in solvers:
        style = solver_style(solver, solvers)
        x = np.concatenate([taus, [right]])
        y = np.concatenate([fractions[solver], [fractions[solver][-1]]])
        solved = sum(math.isfinite(t) for t in times[solver].values())
        ax.step(
            x,
            y,
            where="post",
            color=style["color"],
            ls=style["linestyle"],
            lw=2.0,
            label=f"{solver} (solved {solved}/{n})",
        )
    ax.set_xscale("log", base=2)
    ax.set_xlim(1.0, right)
    ax.set_ylim(-0.02, 1.02)
    ax.set_xlabel("τ: CPU time within this factor of the fastest solver (log₂ scale)")
    ax.set_ylabel("ρ_s(τ): share of instances solved")
    ax.grid(True, which="major", lw=0.4, alpha=0.6)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5, frameon=False)
    rule = "° runs count as solved" if count_colliding else "° runs count as not solved"
    ax.set_title(f"Performance profiles of CPU time — {n} instances, start 0 ({rule})", fontsize=11)
    jobs = highest_jobs(records)
    if jobs > 1:
        ax.text(
            0.0,
            -0.16,
            f"timings under -j {jobs} (shared machine)",
            transform=ax.transAxes,
            fontsize=8,
            color="0.35",
        )
    fig.tight_layout()
    return save(fig, stem)


def objective_figure(records: list[dict], stem: Path, count_colliding: bool = True) -> list[Path]:
    """f / f_best per instance as a dodged dot plot, one marker and colour per solver; [png, pdf]."""
    best, relative = relative_objectives(records, count_colliding)
    frame = cells(records)
    instances = instance_order(_instances(frame))
    solvers = solver_order(frame["solver"].astype(str))
    width = 0.8 / max(len(solvers), 1)
    fig = Figure(figsize=(max(9.0, 0.72 * len(instances) + 3.5), 5.8))
    ax = fig.subplots()
    lowest, highest = 1.0, 1.0
    for k, solver in enumerate(solvers):
        style = solver_style(solver, solvers)
        for i, p in enumerate(instances):
            if p not in relative.get(solver, {}):
                continue
            ratio, collides = relative[solver][p]
            lowest, highest = min(lowest, ratio), max(highest, ratio)
            ax.plot(
                i - 0.4 + width * (k + 0.5),
                ratio,
                ls="",
                marker=style["marker"],
                ms=6.5,
                mec=style["color"],
                mfc="none" if collides else style["color"],
                mew=1.4,
            )
    for i in range(len(instances) - 1):
        ax.axvline(i + 0.5, color="0.85", lw=0.8)
    parts = [p[1] is None for p in instances]
    if any(parts) and not all(parts):
        ax.axvline(sum(parts) - 0.5, color="0.4", lw=1.2)
    ax.set_yscale("log")
    ax.set_ylim(lowest / 1.3, highest * 1.6)
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    labels = [
        f"{instance_label(p, chr(10))}\n{best[p]:.4g}" if p in best else f"{instance_label(p, chr(10))}\n—"
        for p in instances
    ]
    ax.set_xticks(range(len(instances)), labels, fontsize=7.5)
    ax.set_xlim(-0.5, len(instances) - 0.5)
    ax.set_ylabel("f / f_best (log scale)")
    ax.set_xlabel("instance (problem, Δ) and its f_best")
    ax.grid(True, axis="y", which="major", lw=0.4, alpha=0.6)
    handles = [
        Line2D(
            [],
            [],
            ls="",
            marker=solver_style(s, solvers)["marker"],
            color=solver_style(s, solvers)["color"],
            ms=6.5,
            label=s,
        )
        for s in solvers
    ]
    handles += [
        Line2D([], [], ls="", marker="o", color="0.3", ms=6.5, label="solved"),
        Line2D(
            [], [], ls="", marker="o", mfc="none", mec="0.3", mew=1.4, ms=6.5, label="solved, collides (°)"
        ),
    ]
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5, frameon=False)
    ax.set_title("Objective relative to the best solved objective per instance (start 0)", fontsize=11)
    fig.tight_layout()
    return save(fig, stem)
