"""The instances a sweep solves: each problem of a config at each Δ it is built at, with the grids
(fixed, adaptive) solved on it, and θf from the spec, the scene's [reference] or the reference Pa
solve — or, when that fails, the reason its jobs are recorded `skipped`."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from ..judge.reference import reference_theta_f
from ..models.catalog import resolve_instance, resolve_scene
from ..problem.instance import Instance, bounce_posture_instance
from ..problem.motion import TimeGrid, time_grid
from ..problem.scene import Scene
from .config import ProblemSpec, SweepConfig


@dataclass(frozen=True)
class Skipped:
    """A Pb that has no θf (its reference Pa solve failed): its jobs become `skipped` records."""

    scene: Scene
    grid: TimeGrid
    reason: str


def _grids_by_step(config: SweepConfig, part: str) -> list[tuple[float | None, tuple[str, ...]]]:
    """Each Δ a problem is built at, once, with the grids (fixed, adaptive) that start from it."""
    by_steps: dict[int | None, tuple[float | None, list[str]]] = {}
    for grid, dt in config.grids_of(part):
        steps = time_grid(dt).n_steps if dt is not None else None
        by_steps.setdefault(steps, (dt, []))[1].append(grid)
    return [(dt, tuple(grids)) for dt, grids in by_steps.values()]


def planned_instances(
    spec: ProblemSpec, config: SweepConfig, run_id: str
) -> Iterator[tuple[Instance | Skipped, tuple[str, ...]]]:
    """The instances of one problem of a sweep, each with the grids solved on it: Pa once; Pb at
    every Δ, with θf from the spec, the scene's [reference], or else the reference Pa solve (run
    once for all Δ)."""
    scene, part = resolve_scene(spec.problem, spec.scene_file, None if spec.problem else spec.part)
    if part == "a":
        yield resolve_instance(scene, "a", None), ("fixed",)
        return
    steps = _grids_by_step(config, "b")
    if spec.theta_f_deg is not None or scene.reference is not None:
        for dt, grids in steps:
            yield resolve_instance(scene, "b", dt, spec.theta_f_deg), grids
        return
    theta_f, reason = reference_theta_f(scene, run_id, config.time_limit_s)
    for dt, grids in steps:
        assert dt is not None
        grid = time_grid(dt)
        instance = (
            Skipped(scene, grid, reason) if theta_f is None else bounce_posture_instance(scene, grid, theta_f)
        )
        yield instance, grids
