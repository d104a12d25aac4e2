"""Sweep configs (configs/*.toml, docs/harness.md §6): load and validate.

problems = ["P1a", "P1b", "path/to/scene.toml:b"]   # names, or scene files with :a / :b
dts = [0.1, 0.05, 0.025]                           # for Pb only
grids = ["fixed", "adaptive"]                      # fixed × every Δ; adaptive once, from adaptive_dt
adaptive_dt = 0.1                                  # the adaptive loop's starting grid
max_rounds = 30                                    # the adaptive loop's round limit
certify = false                                    # the continuous-time certificate on fixed grids too
solvers = ["ipopt", "snopt"]
repeats = 1
starts = 1                                         # K: start 0 = θ0, 1 … K−1 scrambled Sobol
perturbed = 0                                      # P: copies of start 0 moved by ±1e-7 rad noise
time_limit_s = 60
[options.ipopt]        # per solver, as --option
max_iter = 500
[limits.scip]          # per solver: time_limit_s (any part), pb_time_limit_s (Pb only)
pb_time_limit_s = 20
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import packaged_or_given
from ..continuous.exchange import ADAPTIVE_DT, MAX_ROUNDS, MAX_ROUNDS_LIMIT
from ..errors import UserError
from ..models.catalog import PROBLEM_NAME, parse_problem, resolve_scene
from ..problem.motion import time_grid
from ..problem.tomlcheck import Table, load_toml
from ..solvers import registry
from ..solvers.registry import solver_options
from ..store.records import GRIDS
from .limits import MAX_FORCED_SOLVES, MAX_SOLVES

MAX_TIME_LIMIT_S = 7 * 24 * 3600.0  # a week: a longer limit is no limit, and a hang would never end


@dataclass(frozen=True)
class ProblemSpec:
    problem: str | None  # "P1a" … or None for a scene file
    scene_file: Path | None
    part: str
    theta_f_deg: tuple[float, ...] | None = None  # Pb only: θf instead of the scene's [reference]


@dataclass(frozen=True)
class SweepConfig:
    """A sweep: from a config file (`file`) or from `aros-bench run`'s flags (file None). Options are
    kept as given; `options_for` gives the checked, merged options a solve runs with."""

    file: Path | None
    problems: tuple[ProblemSpec, ...]
    dts: tuple[float, ...]
    solvers: tuple[str, ...]
    repeats: int = 1
    starts: int = 1
    time_limit_s: float = 60.0
    options: dict[str, dict[str, Any]] = field(default_factory=dict)
    limits: dict[str, dict[str, float]] = field(default_factory=dict)
    grids: tuple[str, ...] = ("fixed",)
    adaptive_dt: float = ADAPTIVE_DT
    max_rounds: int = MAX_ROUNDS
    certify: bool = False
    perturbed: int = 0

    def grids_of(self, part: str) -> list[tuple[str, float | None]]:
        """(grid, Δ) of every instance a problem of this part gets: Pa once; Pb fixed × every Δ
        and adaptive once, from adaptive_dt."""
        if part == "a":
            return [("fixed", None)]
        found: list[tuple[str, float | None]] = []
        if "fixed" in self.grids:
            found.extend(("fixed", dt) for dt in self.dts)
        if "adaptive" in self.grids:
            found.append(("adaptive", self.adaptive_dt))
        return found

    def options_for(self, solver: str) -> dict[str, Any]:
        return solver_options(solver, self.options.get(solver, {}))

    def time_limit(self, solver: str, part: str) -> float:
        mine = self.limits.get(solver, {})
        if part == "b" and "pb_time_limit_s" in mine:
            return mine["pb_time_limit_s"]
        return mine.get("time_limit_s", self.time_limit_s)

    def planned(self, repeats: int | None = None) -> list[tuple[str, float | None, str, int, float]]:
        """(problem, Δ, solver, solves, time limit per solve in s) of every cell of the sweep, before
        anything is built; a scene file counts under its own path."""
        per_cell = (self.starts + self.perturbed) * (repeats or self.repeats)
        cells = []
        for spec in self.problems:
            name = spec.problem or f"{spec.scene_file}:{spec.part}"
            for grid, dt in self.grids_of(spec.part):
                shown = name if grid == "fixed" else f"{name} adaptive"
                for solver in self.solvers:
                    cells.append((shown, dt, solver, per_cell, self.time_limit(solver, spec.part)))
        return cells

    def check_size(self, repeats: int | None, force: bool) -> int:
        """The number of solves planned; UserError above MAX_SOLVES unless forced."""
        count = sum(cell[3] for cell in self.planned(repeats))
        if count > MAX_FORCED_SOLVES:
            raise UserError(
                f"this plans {count:,} solves, more than {MAX_FORCED_SOLVES:,} even --force runs "
                "(the plan is held in memory): split it into several sweeps"
            )
        if count > MAX_SOLVES and not force:
            raise UserError(
                f"this plans {count:,} solves (more than {MAX_SOLVES:,}); add --force to run them"
            )
        return count


def _problem(top: Table, text: str, base: Path) -> ProblemSpec:
    if PROBLEM_NAME.match(text):
        try:
            parse_problem(text)
        except UserError as exc:
            raise top.fail("problems", str(exc)) from None
        return ProblemSpec(text, None, text[-1])
    path, sep, part = text.rpartition(":")
    if not sep or part not in ("a", "b") or not path.endswith(".toml"):
        raise top.fail("problems", f"{text!r} is neither a problem name (P1a … P4b) nor FILE.toml:a|b")
    scene = Path(path)
    scene = scene if scene.is_absolute() else Path(os.path.normpath(base / scene))  # no "configs/../"
    try:
        resolve_scene(None, scene, part)
    except UserError as exc:
        raise top.fail("problems", str(exc)) from None
    return ProblemSpec(None, scene, part)


def _distinct(top: Table, key: str, values: list) -> None:
    """A sweep names each entry once: a repeated one would write its records twice."""
    repeated = sorted({str(v) for v in values if values.count(v) > 1})
    if repeated:
        raise top.fail(key, f"names {', '.join(repeated)} more than once")


def _scene_key(spec: ProblemSpec) -> tuple[Path, str]:
    """The file and part a problem entry means, however it is spelled."""
    scene = parse_problem(spec.problem)[0] if spec.problem else Path(str(spec.scene_file))
    return scene.resolve(), spec.part


def _distinct_solves(top: Table, key: str, meanings: list[str], spelled: list[str]) -> None:
    """Two spellings of one problem (P1a and problems/P1.toml:a) or one grid (0.5, 0.50000000001)
    would write the same solves twice."""
    for i, meaning in enumerate(meanings):
        if meaning in meanings[:i]:
            first = spelled[meanings.index(meaning)]
            raise top.fail(key, f"{spelled[i]} is the same as {first}")


def _continuous_keys(top: Table) -> tuple[tuple[str, ...], float, int]:
    """grids, adaptive_dt and max_rounds (docs/continuous.md)."""
    grids = tuple(top.strings("grids", ["fixed"]))
    _distinct(top, "grids", list(grids))
    for grid in grids:
        if grid not in GRIDS:
            raise top.fail("grids", f"{grid!r} is not a grid: use fixed or adaptive")
    if not grids:
        raise top.fail("grids", "names no grid")
    adaptive_dt = top.number("adaptive_dt", ADAPTIVE_DT, positive=True)
    try:
        time_grid(adaptive_dt)
    except UserError as exc:
        raise top.fail("adaptive_dt", str(exc)) from None
    max_rounds = top.integer("max_rounds", MAX_ROUNDS, minimum=1)
    if max_rounds > MAX_ROUNDS_LIMIT:
        raise top.fail("max_rounds", f"{max_rounds} is not a round limit (at most {MAX_ROUNDS_LIMIT})")
    return grids, adaptive_dt, max_rounds


def load_config(path: Path) -> SweepConfig:
    path = packaged_or_given(path)
    top = Table(load_toml(path), path)
    names = top.strings("problems")
    _distinct(top, "problems", names)
    problems = tuple(_problem(top, p, path.parent) for p in names)
    if not problems:
        raise top.fail("problems", "names no problem")
    _distinct_solves(top, "problems", [str(_scene_key(spec)) for spec in problems], names)
    dts = top.number_list("dts", [])
    _distinct(top, "dts", list(dts))
    for dt in dts:
        try:
            time_grid(dt)
        except UserError as exc:
            raise top.fail("dts", str(exc)) from None
    _distinct_solves(top, "dts", [str(time_grid(dt).n_steps) for dt in dts], [f"{dt:g}" for dt in dts])
    grids, adaptive_dt, max_rounds = _continuous_keys(top)
    certify = top.boolean("certify", False)
    if any(p.part == "b" for p in problems) and not dts and "fixed" in grids:
        raise top.fail("dts", "Pb problems need at least one Δ")
    solvers = tuple(top.strings("solvers"))
    if not solvers:
        raise top.fail("solvers", "names no solver")
    _distinct(top, "solvers", list(solvers))
    for name in solvers:
        try:
            registry.get(name)
        except UserError as exc:
            raise top.fail("solvers", str(exc)) from None
    repeats = top.integer("repeats", 1, minimum=1)
    starts = top.integer("starts", 1, minimum=1)
    perturbed = top.integer("perturbed", 0, minimum=0)
    time_limit_s = top.number("time_limit_s", 60.0, positive=True, most=MAX_TIME_LIMIT_S)
    options: dict[str, dict[str, Any]] = {}
    option_table = top.table("options", required=False)
    for solver in list(option_table.data):
        values = option_table.table(solver).data
        if solver not in solvers:
            raise option_table.fail(solver, "options for a solver that the sweep does not run")
        try:
            solver_options(solver, values)
        except UserError as exc:
            raise option_table.fail(solver, str(exc)) from None
        options[solver] = dict(values)
    limits: dict[str, dict[str, float]] = {}
    limit_table = top.table("limits", required=False)
    for solver in list(limit_table.data):
        entry = limit_table.table(solver)
        if solver not in solvers:
            raise limit_table.fail(solver, "limits for a solver that the sweep does not run")
        limits[solver] = {
            k: entry.number(k, positive=True, most=MAX_TIME_LIMIT_S)
            for k in ("time_limit_s", "pb_time_limit_s")
            if entry.has(k)
        }
        entry.done()
    option_table.done()
    limit_table.done()
    top.done()
    return SweepConfig(
        path,
        problems,
        dts if "fixed" in grids else (),
        solvers,
        repeats,
        starts,
        time_limit_s,
        options,
        limits,
        grids,
        adaptive_dt,
        max_rounds,
        certify,
        perturbed,
    )
