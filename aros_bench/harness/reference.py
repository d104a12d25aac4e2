"""The reference Pa solve that gives Pb its θf (docs/model.md §8), and `make reference`, which stores
it in the scene files' [reference] tables.

    python -m aros_bench.reference problems/P1.toml problems/P2.toml ...
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..problem.instance import final_posture_instance
from ..problem.scene import Scene, load_scene
from ..store.files import write_text_atomic
from ..store.records import Record
from .prepare import prepare, start_points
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
    scene: Scene, problem_flag: str, time_limit_s: float = 60.0, run_id: str | None = None
) -> ReferenceSolve:
    """Best verified-optimal ipopt result over the deterministic 16-start set (θ0 first)."""
    prepared = prepare(final_posture_instance(scene))
    run_id = run_id or new_run_id()
    records = [
        solve_one(prepared, REFERENCE_SOLVER, None, time_limit_s, run_id, start=k, start_free=x0)
        for k, x0 in enumerate(start_points(prepared, REFERENCE_STARTS))
    ]
    optimal = [r for r in records if r.status == Status.OPTIMAL]
    command = f"aros-bench run {problem_flag} --solver {REFERENCE_SOLVER} --starts {REFERENCE_STARTS}"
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
        return scene.reference.theta_f_rad, ""
    solve = reference_final_posture(scene, f"--scene {scene.file} --part a", time_limit_s, run_id)
    return solve.theta_f_rad, solve.reason


def reference_table(theta_f_rad: np.ndarray, obtained: str) -> str:
    degrees = ", ".join(f"{math.degrees(v):.15g}" for v in theta_f_rad)
    quoted = obtained.replace("\\", "\\\\").replace('"', '\\"')
    return f'[reference]\ntheta_f_deg = [{degrees}]\nobtained = "{quoted}"\n'


def replace_reference(text: str, table: str) -> str:
    """The scene text with its [reference] table (if any) replaced by `table`, at the end."""
    lines = text.splitlines(keepends=True)
    kept, skipping = [], False
    for line in lines:
        stripped = line.strip()
        if stripped.startswith("["):
            skipping = stripped == "[reference]"
        if not skipping:
            kept.append(line)
    body = "".join(kept).rstrip() + "\n\n"
    return body + table


def write_reference(path: Path) -> str:
    scene = load_scene(path)
    flag = (
        f"--problem {scene.name}a" if path.resolve().parent.name == "problems" else f"--scene {path} --part a"
    )
    solve = reference_final_posture(scene, flag)
    if solve.theta_f_rad is None:
        raise UserError(f"{path}: {solve.reason}")
    write_text_atomic(
        path, replace_reference(path.read_text(), reference_table(solve.theta_f_rad, solve.obtained))
    )
    return solve.obtained


def main(argv: list[str]) -> int:
    if not argv:
        print("usage: python -m aros_bench.reference SCENE.toml ...", file=sys.stderr)
        return 2
    try:
        for name in argv:
            print(f"{name}: {write_reference(Path(name))}", file=sys.stderr)
    except UserError as exc:
        print(f"aros-bench: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
