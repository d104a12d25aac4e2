"""The reference Pa solve that gives Pb its θf (docs/model.md §8), and `aros-bench reference
SCENE…` (`make reference` for the packaged scenes), which stores it in the scene files' [reference]."""

from __future__ import annotations

import math
import os
import re
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..models.catalog import reference_posture, resolve_instance
from ..nlp.prepared import prepare, start_points
from ..problem.instance import Instance, bounce_posture_instance, final_posture_instance, problem_name
from ..problem.motion import time_grid
from ..problem.scene import Scene, load_scene
from ..store.files import write_text_atomic
from ..store.records import Record
from .solve import new_run_id, solve_one
from .status import Status

REFERENCE_SOLVER = "ipopt"
REFERENCE_STARTS = 16


@dataclass
class ReferenceSolve:
    theta_f_rad: np.ndarray | None  # None when no start was verified optimal
    obtained: str
    reason: str
    records: list[Record]


def reference_final_posture(
    scene: Scene,
    problem_flag: str,
    time_limit_s: float = 60.0,
    run_id: str | None = None,
    solver: str = REFERENCE_SOLVER,
    starts: int = REFERENCE_STARTS,
) -> ReferenceSolve:
    """Best verified-optimal result of `solver` (ipopt) over the deterministic `starts`-start set
    (16; θ0 first)."""
    prepared = prepare(final_posture_instance(scene))
    run_id = run_id or new_run_id()
    records = [
        solve_one(prepared, solver, None, time_limit_s, run_id, start=k, start_free=x0)
        for k, x0 in enumerate(start_points(prepared, starts))
    ]
    optimal = [r for r in records if r.status == Status.OPTIMAL]
    command = f"aros-bench run {problem_flag} --solver {solver} --starts {starts}"
    if not optimal:
        statuses = sorted({r.status for r in records})
        return ReferenceSolve(
            None,
            command,
            f"the reference Pa solve ({command}) found no optimal "
            f"final posture (statuses: {', '.join(statuses)})",
            records,
        )
    best = min(optimal, key=lambda r: (r.objective, r.start))
    obtained = (
        f"{command} (aros-bench {version('aros-bench')}, casadi {version('casadi')}): "
        f"best of start {best.start}, objective {best.objective:.9f}"
    )
    return ReferenceSolve(np.array(best.x), obtained, "", records)


def reference_theta_f(scene: Scene, run_id: str, time_limit_s: float = 60.0) -> tuple[np.ndarray | None, str]:
    """Pb's θf for a scene: its [reference], else the reference Pa solve; (None, why) if that fails."""
    if scene.reference is not None:
        return reference_posture(scene), ""
    solve = reference_final_posture(scene, f"--scene {scene.shown} --part a", time_limit_s, run_id)
    return solve.theta_f_rad, solve.reason


def problem_instance(
    scene: Scene,
    part: str,
    dt: float | None,
    theta_f_deg: Sequence[float] | None = None,
    time_limit_s: float = 60.0,
) -> Instance:
    """The instance of one part of a scene, as `run` would solve it: a Pb takes θf from
    --theta-f-deg, the scene's [reference], or else the reference Pa solve (UserError with its
    reason when that finds no final posture). `export`, `plot` and `verify-point` use it."""
    if part == "a" or theta_f_deg is not None or scene.reference is not None:
        return resolve_instance(scene, part, dt, theta_f_deg)
    if dt is None:
        raise UserError(f"{problem_name(scene.name, 'b')} needs --dt (e.g. --dt 0.05)")
    grid = time_grid(dt)  # bad input before the reference solve runs
    theta_f, reason = reference_theta_f(scene, new_run_id(), time_limit_s)
    if theta_f is None:
        raise UserError(f"{problem_name(scene.name, 'b')} has no final posture θf: {reason}")
    return bounce_posture_instance(scene, grid, theta_f)


def reference_table(theta_f_rad: np.ndarray, obtained: str, sliding: Sequence[bool] = ()) -> str:
    """The [reference] table: θf in degrees, a sliding joint's value (`sliding`) in mm."""
    slides = list(sliding) or [False] * len(theta_f_rad)
    degrees = ", ".join(
        f"{v if slide else math.degrees(v):.15g}" for v, slide in zip(theta_f_rad, slides, strict=True)
    )
    quoted = obtained.replace("\\", "\\\\").replace('"', '\\"')
    return f'[reference]\ntheta_f_deg = [{degrees}]\nobtained = "{quoted}"\n'


# a TOML table header, [name] or [[name]], spaces and a comment allowed: what the parser accepts
TABLE_HEADER = re.compile(r"^\s*\[\[?(?P<name>[^\[\]]+)\]\]?\s*(#.*)?$")


def replace_reference(text: str, table: str) -> str:
    """The scene text with its [reference] table (if any) replaced by `table`, at the end."""
    lines = text.splitlines(keepends=True)
    kept, skipping = [], False
    for line in lines:
        header = TABLE_HEADER.match(line)
        if header:
            skipping = header["name"].strip() == "reference"
        if not skipping:
            kept.append(line)
    body = "".join(kept).rstrip() + "\n\n"
    updated = body + table
    if tomllib.loads(updated).get("reference", {}).get("theta_f_deg") is None:
        raise UserError("the scene's [reference] could not be replaced: write it by hand")
    return updated


def write_reference(
    path: Path, solver: str = REFERENCE_SOLVER, starts: int = REFERENCE_STARTS, time_limit_s: float = 60.0
) -> str:
    """Solve the scene's Pa and write its θf into the file (the file a link points to, in place)."""
    path = Path(path).resolve()
    scene = load_scene(path)
    if not os.access(path, os.W_OK):
        raise UserError(f"{scene.shown}: not writable, so its [reference] cannot be written")
    if path.resolve().parent.name == "problems":
        flag = f"--problem {problem_name(scene.name, 'a')}"
    else:  # a packaged scene in a folder (problems/panda/P1.toml) as any clone names it
        flag = f"--scene {scene.shown if scene.shown.startswith('problems/') else path} --part a"
    solve = reference_final_posture(scene, flag, time_limit_s, solver=solver, starts=starts)
    if solve.theta_f_rad is None:
        raise UserError(f"{path}: {solve.reason}")
    write_text_atomic(
        path,
        replace_reference(
            path.read_text(), reference_table(solve.theta_f_rad, solve.obtained, list(scene.robot.prismatic))
        ),
    )
    return solve.obtained
