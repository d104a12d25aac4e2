"""What preparing an instance will cost, said before it starts, and the CPU bound it runs under
(issue 22 item 26; docs/harness.md, "Preparation").

A Pb's preparation is, on the compiled engine, the first compile of the engine for its object count
(nlp/compile_notice.estimate_s: none once cached) and then the instance's rows over its grid; on
the flat SX path (no compiler, AROS_BENCH_ENGINE=sx, or a compile past cache.COMPILE_TIMEOUT_S)
casadi's own build. The figures below were measured on the 2-core development machine under a
2-core stress (load 3–6), by bench-style preparation of P4's scene with K obstacles of 10 mm added
far below the table (present as rows, never binding), each K in a fresh process; CPU seconds and
peak RSS of that process:

- the Pyomo model, N_T = 10: 3.6 and 7.4 s for K = 128 and 256: 0.0029 s per instant and object;
- SX path, N_T = 10: K = 8, 16, 32, 128, 256 took 2.1, 3.4, 5.9, 23.3, 46.5 s and 185, 220, 287,
  686, 1209 MB (linear in K throughout): 0.018 s and 0.42 MB per instant and object above 1.0 s
  and 150 MB;
- compiled engine, N_T = 10, engine cached: 0.3–0.4 s for K = 8 and 16 (P4b at N_T = 200: 2.1 s
  and 282 MB, the older figure of sweep.py): 0.0035 s and 0.47 MB per instant and object;
- the first compile for K + 1 = 9 and 17 objects: 152 and 161 s wall, 89 and 72 s CPU of the
  compiler, which peaked at 1.0 and 0.8 GB (now in compile_notice.MEASURED_S, whose wall-clock
  estimate is used here as it is: more than the compile's CPU, and what decides whether it passes
  cache.COMPILE_TIMEOUT_S);
- Pa: 0.15, 0.43 and 1.05 s for K = 8, 32 and 64: 0.016 s per object.

The bound: a preparation may use max(PREPARE_MIN_S, the largest solve limit of its jobs) CPU
seconds; one estimated above that, or above half the machine's memory, is refused without
--force, and with --force its bound is raised to twice its estimate, so that it may finish but not
run away.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from ..errors import UserError
from ..judge.record_view import instance_label
from ..models.catalog import resolve_scene
from ..nlp import cache, compile_notice, engine
from ..problem.motion import time_grid
from ..problem.scene import Scene
from .config import SweepConfig

PREPARE_MIN_S = 300.0  # CPU seconds any preparation may take, whatever the solve limit
PYOMO_S_PER_CELL = 0.0029  # per instant and object, the Pyomo model (either path)
SX_S_PER_CELL, SX_MB_PER_CELL = 0.018 + PYOMO_S_PER_CELL, 0.42  # per instant and object, flat SX
C_S_PER_CELL, C_MB_PER_CELL = 0.0035 + PYOMO_S_PER_CELL, 0.47  # per instant and object, compiled
PA_S_PER_OBJECT = 0.016
BASE_S, BASE_MB = 1.0, 150.0  # the Pyomo model and the rest, any instance
COMPILER_MB = 1000.0  # the C compiler's own peak, measured at 9 and 17 objects
NOTE_S = 30.0  # a preparation estimated longer is announced


@dataclass(frozen=True)
class Cost:
    """A preparation's estimated CPU seconds and peak memory (MB), and what they are made of."""

    cpu_s: float
    mb: float
    why: str

    def words(self) -> str:
        return f"about {self.cpu_s:.0f} s CPU and {self.mb / 1024:.1f} GiB ({self.why})"


def _compiled_here(scene: Scene, n_objects: int) -> bool | None:
    """True: the engine for this count is cached; False: it would be compiled; None: the flat SX
    path runs (no compiler, an unusable cache, or AROS_BENCH_ENGINE=sx)."""
    if engine.wanted_engine() != "c":
        return None
    try:
        if cache.lookup(f"aros_point_{n_objects}", engine.recipe(scene.robot, n_objects)) is not None:
            return True
        cache.compiler_identity()
    except cache.EngineUnavailable:
        return None
    return False


def instance_cost(scene: Scene, part: str, n_steps: int | None) -> Cost:
    """The estimate for one instance of `scene` (a Pb at N_T = n_steps)."""
    n_objects = len(scene.obstacles) + 1
    if part == "a" or n_steps is None:
        return Cost(BASE_S + PA_S_PER_OBJECT * n_objects, BASE_MB, f"Pa with {n_objects} objects")
    cells = n_steps * n_objects
    sx = Cost(BASE_S + SX_S_PER_CELL * cells, BASE_MB + SX_MB_PER_CELL * cells, "the flat SX path")
    cached = _compiled_here(scene, n_objects)
    if cached is None:
        return sx
    build_s, build_mb = BASE_S + C_S_PER_CELL * cells, BASE_MB + C_MB_PER_CELL * cells
    if cached:
        return Cost(build_s, build_mb, f"the compiled engine for {n_objects} objects, cached")
    compile_s = compile_notice.estimate_s(n_objects)
    if compile_s > cache.COMPILE_TIMEOUT_S:  # the compile would be stopped, then the SX path runs
        why = f"a compile for {n_objects} objects stopped at {cache.COMPILE_TIMEOUT_S} s, then the SX path"
        return Cost(cache.COMPILE_TIMEOUT_S + sx.cpu_s, max(COMPILER_MB, sx.mb), why)
    why = f"a first compile of the engine for {n_objects} objects, about {compile_s:.0f} s"
    return Cost(compile_s + build_s, max(COMPILER_MB, build_mb), why)


def prepare_bound_s(limit_s: float, cost: Cost | None = None, forced: bool = False) -> float:
    """CPU seconds a preparation whose jobs' largest solve limit is `limit_s` may use."""
    bound = max(PREPARE_MIN_S, limit_s)
    return max(bound, 2 * cost.cpu_s) if forced and cost is not None else bound


def machine_mb() -> float:
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20


def config_costs(config: SweepConfig) -> list[tuple[str, Cost, float]]:
    """(instance, estimate, largest solve limit) of every instance a sweep prepares, before any
    of them is built (a scene file counts under its own path)."""
    found = []
    for spec in config.problems:
        scene, part = resolve_scene(spec.problem, spec.scene_file, None if spec.problem else spec.part)
        name = spec.problem or f"{spec.scene_file}:{spec.part}"
        limit = max(config.time_limit(solver, part) for solver in config.solvers)
        steps = {None if dt is None else time_grid(dt).n_steps: dt for _, dt in config.grids_of(part)}
        for n_steps, dt in steps.items():
            shown = instance_label((name, dt, "fixed")) + ("" if dt is None else f" (N_T = {n_steps})")
            found.append((shown, instance_cost(scene, part, n_steps), limit))
    return found


def over_bound(cost: Cost, limit_s: float) -> str:
    """Why a preparation of this estimate is refused without --force ("" if it is not)."""
    bound, half = prepare_bound_s(limit_s), machine_mb() / 2
    if cost.cpu_s > bound:
        return f"more than its bound of {bound:g} s CPU"
    if cost.mb > half:
        return f"more than half this machine's {2 * half / 1024:.0f} GiB"
    return ""


def check_cost(config: SweepConfig, force: bool) -> None:
    """UserError, one line, for the first instance whose preparation is estimated past its bound
    or past half the machine's memory, unless forced."""
    if force:
        return
    for shown, cost, limit in config_costs(config):
        if why := over_bound(cost, limit):
            raise UserError(
                f"preparing {shown} would take {cost.words()}, {why}; add --force to run it "
                "anyway (its bound is then twice the estimate)"
            )
