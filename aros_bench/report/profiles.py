"""Dolan–Moré performance profiles of CPU time, and each solver's objective relative to the best.

Dolan & Moré (2002), "Benchmarking optimization software with performance profiles": for instance p
and solver s with time t_{p,s} (∞ when s did not solve p), the ratio r_{p,s} = t_{p,s} / min_s t_{p,s};
the profile ρ_s(τ) = |{p : r_{p,s} ≤ τ}| / n_p is the share of all n_p instances that s solved within a
factor τ of the fastest solver. ρ_s(1) = how often s was the fastest, ρ_s(∞) = how often it solved at
all. An instance nobody solved stays in n_p (no solver gets it at any τ).

Decisions, from records (`performance_times`, `relative_objectives`; the pairs are report/pairs.py's):
- An instance is (problem, Δ, grid) and the profiles run over (instance, start) pairs: every Pa
  problem, every Pb at each Δ of the run on each grid it ran on (fixed, or adaptive from its starting
  Δ), at every start of the run. Perturbed copies of start 0 are left out (they feed the stability
  statistic).
- Time = the median `cpu_s` over a pair's repeats; status and objective of the repeat the tables
  would show (the first of the best cell kind).
- Solved = status `optimal` and, for every Pb, `collision_free` true (judge/record_view.py
  SOLVED_RULE): a Pb that is optimal on its grid but collides between grid points (the tables' °)
  is NOT solved — the profile measures motions that are collision-free, not the solver's claim on
  its grid. Adaptive
  records are certified; they must be collision-free too. Every other status counts as ∞, a
  `feasible` point too. A solved pair without a CPU time counts as ∞.
- Times are floored at TIME_FLOOR_S (1 µs, below the CPU clock's resolution) so that a time of 0
  does not divide by zero.
- Relative objective = f / f_best per pair, f_best = the lowest objective among the solved outcomes
  of that pair; f_best is floored at OBJECTIVE_FLOOR.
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

from ..judge.record_view import SOLVED_RULE
from .cells import highest_jobs, solver_order
from .figure_files import save
from .pairs import PairKey, outcomes, pair_label, pair_sort_key, pairs_summary
from .ticks import plain_log_ticks

TIME_FLOOR_S = 1e-6
OBJECTIVE_FLOOR = 1e-12
InstanceKey = tuple[str, float | None]  # (problem, Δ); Δ None for Pa: the page's motions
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


def instance_order(instances) -> list[InstanceKey]:
    """(problem, Δ) keys (the page's motions): Pa first, then Pb; problems in natural order; Δ
    descending (the tables' order)."""

    def key(p: InstanceKey):
        problem, dt = p
        digits = "".join(ch for ch in problem if ch.isdigit())
        return (dt is not None, problem[-1], int(digits or 0), problem, -(dt or 0.0))

    return sorted(set(instances), key=key)


def performance_times(records: list[dict]) -> dict[str, dict[PairKey, float]]:
    """{solver: {(instance, start): median cpu_s, or ∞ when not solved}} over every pair of the
    records (perturbed copies left out); solved as judge/record_view.py SOLVED_RULE says."""
    times: dict[str, dict[PairKey, float]] = {}
    for (solver, pair), outcome in outcomes(records).items():
        cpu = outcome.cpu_s
        times.setdefault(solver, {})[pair] = cpu if outcome.solved and cpu is not None else math.inf
    return times


def relative_objectives(
    records: list[dict],
) -> tuple[dict[PairKey, float], dict[str, dict[PairKey, float]]]:
    """({pair: f_best}, {solver: {pair: f / f_best}}) over the solved outcomes."""
    solved = [
        (solver, pair, float(o.objective))
        for (solver, pair), o in outcomes(records).items()
        if o.solved and o.objective is not None
    ]
    best: dict[PairKey, float] = {}
    for _, pair, f in solved:
        best[pair] = min(f, best.get(pair, math.inf))
    relative: dict[str, dict[PairKey, float]] = {}
    for solver, pair, f in solved:
        relative.setdefault(solver, {})[pair] = f / max(best[pair], OBJECTIVE_FLOOR)
    return best, relative


def all_pairs(records: list[dict]) -> list[PairKey]:
    """Every (instance, start) pair of the records, in order."""
    return sorted({pair for _, pair in outcomes(records)}, key=pair_sort_key)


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


def profile_caption(records: list[dict]) -> str:
    """What the profile figure shows: the pairs, how many, and the rule for solved."""
    text = (
        f"Dolan–Moré performance profiles of CPU time over {pairs_summary(records, all_pairs(records))}. "
        "ρ_s(τ) is the share of the pairs that solver s solved within a factor τ of the fastest "
        "solver on that pair; left end = how often s was fastest, right end = how often it solved "
        f"at all. CPU = the median over repeats; {SOLVED_RULE}; a failure counts as ∞."
    )
    jobs = highest_jobs(records)
    if jobs > 1:
        text += f" Timings under -j N > 1 are not comparable (these records: -j {jobs})."
    return text


def objective_caption(records: list[dict]) -> str:
    """What the relative-objective figure shows."""
    return (
        "Objective of each solver relative to the best solved objective of the pair, f / f_best "
        "(log scale; 1 = the best known here), over "
        f"{pairs_summary(records, all_pairs(records))}; f_best is printed under each pair. Only solved "
        f"runs are shown: {SOLVED_RULE}."
    )


# ------------------------------------------------------------------------------------------ figures


def profile_figure(records: list[dict], stem: Path) -> list[Path]:
    """The performance profiles as one figure; returns [png, pdf]."""
    times = performance_times(records)
    taus, fractions = performance_profile(times)
    solvers = solver_order(times)
    n = len(all_pairs(records))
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
    ax.set_ylabel("ρ_s(τ): share of (instance, start) pairs solved")
    ax.grid(True, which="major", lw=0.4, alpha=0.6)
    ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5, frameon=False)
    ax.set_title(
        f"Performance profiles of CPU time — {n} (instance, start) pairs (° runs count as failures)",
        fontsize=11,
    )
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


def _tick(pair: PairKey, best: dict[PairKey, float]) -> str:
    f_best = f"{best[pair]:.4g}" if pair in best else "—"
    return f"{pair_label(pair, chr(10))}\n{f_best}"


def objective_figure(records: list[dict], stem: Path) -> list[Path]:
    """f / f_best per pair as a dodged dot plot, one marker and colour per solver; [png, pdf]."""
    best, relative = relative_objectives(records)
    pairs = all_pairs(records)
    solvers = solver_order(solver for solver, _ in outcomes(records))
    width = 0.8 / max(len(solvers), 1)
    fig = Figure(figsize=(max(9.0, 0.72 * len(pairs) + 3.5), 5.8))
    ax = fig.subplots()
    lowest, highest = 1.0, 1.0
    for k, solver in enumerate(solvers):
        style = solver_style(solver, solvers)
        for i, pair in enumerate(pairs):
            if pair not in relative.get(solver, {}):
                continue
            ratio = relative[solver][pair]
            lowest, highest = min(lowest, ratio), max(highest, ratio)
            ax.plot(
                i - 0.4 + width * (k + 0.5),
                ratio,
                ls="",
                marker=style["marker"],
                ms=6.5,
                color=style["color"],
            )
    for i in range(len(pairs) - 1):
        ax.axvline(i + 0.5, color="0.85", lw=0.8)
    parts = [instance[1] is None for instance, _ in pairs]
    if any(parts) and not all(parts):
        ax.axvline(sum(parts) - 0.5, color="0.4", lw=1.2)
    ax.set_yscale("log")
    ax.set_ylim(lowest / 1.3, highest * 1.6)
    plain_log_ticks(ax.yaxis)
    ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
    ax.set_xticks(range(len(pairs)), [_tick(pair, best) for pair in pairs], fontsize=7.5)
    ax.set_xlim(-0.5, len(pairs) - 0.5)
    ax.set_ylabel("f / f_best (log scale)")
    ax.set_xlabel("(instance, start) pair — problem, Δ, grid, start if not 0 — and its f_best")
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
    ax.legend(handles=handles, loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5, frameon=False)
    ax.set_title(
        "Objective relative to the best solved objective per (instance, start) pair "
        "(solved = optimal and collision-free)",
        fontsize=11,
    )
    fig.tight_layout()
    return save(fig, stem)
