"""The named problems P1a … P4b and scene-file problems: from names and flags to an Instance."""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..problem.instance import (
    FINGER_JOINTS,
    SPREAD_JOINT,
    Instance,
    bounce_posture_instance,
    final_posture_instance,
    problem_name,
)
from ..problem.motion import time_grid
from ..problem.scene import Scene, SceneWarning, load_scene, packaged_scene_file, scene_warnings
from ..robot.data import BarrettHand
from ..robot.kinematics import posture
from .feasibility import FEAS_TOL, row_violations
from .geometry import ellipsoid_margin
from .rows import model_size

PAPER_SCENES = ("P1", "P2", "P3", "P4")
PAPER_DTS = (0.1, 0.05, 0.025)
PROBLEM_NAME = re.compile(r"^(?P<scene>P\d+)(?P<part>[ab])$")


def parse_problem(name: str) -> tuple[Path, str]:
    """'P2b' → (packaged P2.toml, 'b')."""
    match = PROBLEM_NAME.match(name or "")
    if not match:
        raise UserError(f"unknown problem {name!r}: expected P1a … P4b, or --scene FILE --part a|b")
    try:
        return packaged_scene_file(match["scene"]), match["part"]
    except UserError:
        raise UserError(
            f"unknown problem {name!r}: the packaged scenes are {', '.join(PAPER_SCENES)}"
        ) from None


def check_final_posture(scene: Scene, theta_f_rad: np.ndarray, what: str) -> np.ndarray:
    """A θf for Pb must be a final posture: the robot's joint count of finite values, the hand
    as Pa holds it (ARoS: θf8 = 0, fingers at θ*), Pa rows hold."""
    theta_f = np.asarray(theta_f_rad, dtype=float)
    n = scene.robot.n_joints
    if theta_f.shape != (n,) or not np.all(np.isfinite(theta_f)):
        raise UserError(f"{what}: expected {n} finite joint angles")
    instance = final_posture_instance(scene)
    if not isinstance(scene.robot.hand, BarrettHand):
        for j, value in instance.fixed.items():
            if abs(theta_f[j - 1] - value) > 1e-8:
                raise UserError(f"{what}: θf{j} must equal the grip's {value:.9g}, got {theta_f[j - 1]:.9g}")
    elif abs(theta_f[SPREAD_JOINT - 1]) > 1e-8:
        raise UserError(f"{what}: θf8 (spread) must be 0, got {math.degrees(theta_f[7]):.6g}°")
    star = instance.grip.theta_star_rad
    for j in FINGER_JOINTS if isinstance(scene.robot.hand, BarrettHand) else ():
        if abs(theta_f[j - 1] - star) > 1e-8:
            raise UserError(
                f"{what}: θf{j} must equal the grip's θ* = {math.degrees(star):.9g}°, "
                f"got {math.degrees(theta_f[j - 1]):.9g}°"
            )
    worst, row = row_violations(instance, theta_f)
    if worst > FEAS_TOL:
        raise UserError(f"{what}: not a feasible final posture: row {row} is violated by {worst:.3g}")
    return theta_f


def resolve_scene(problem: str | None, scene_file: str | Path | None, part: str | None) -> tuple[Scene, str]:
    if (problem is None) == (scene_file is None):
        raise UserError("give either --problem NAME or --scene FILE --part a|b")
    if problem is not None:
        if part is not None:
            raise UserError("--part goes with --scene, not with --problem")
        path, part = parse_problem(problem)
    else:
        if part not in ("a", "b"):
            raise UserError("--scene needs --part a or --part b")
        path = Path(str(scene_file))
    scene = load_scene(path)
    check_static_spheres(scene)
    for text in scene_warnings(scene):
        warnings.warn(text, SceneWarning, stacklevel=2)
    if part == "b":
        reference_posture(scene)
    return scene, part


def check_static_spheres(scene: Scene) -> None:
    """The spheres no joint moves (a base) are not in the model; a scene whose obstacle or target
    comes within its clearance of one cannot be solved, and says so."""
    robot = scene.robot
    if not robot.static_spheres:
        return
    links = posture(robot, list(robot.theta_home_rad)).links
    for sphere in robot.static_spheres:
        centre = links[sphere.link].apply(sphere.centre_mm)
        objects = [(o, scene.obstacle_clearance_mm) for o in scene.obstacles]
        for obj, clearance in [*objects, (scene.target, scene.target_clearance0_mm)]:
            if ellipsoid_margin(centre, sphere.radius_mm, obj, clearance) < 1.0:
                raise UserError(
                    f"{scene.shown}: {obj.name} comes within its clearance of a sphere of "
                    f"{sphere.link}, which no joint moves: no posture can clear it"
                )


def reference_posture(scene: Scene) -> np.ndarray | None:
    """The scene's [reference] θf, checked to be a final posture (None without one). Only a Pb uses
    it, so only a Pb is refused for a stale one (a scene whose target moved), and the message names
    the fix."""
    if scene.reference is None:
        return None
    try:
        return check_final_posture(
            scene, scene.reference.theta_f_rad, f"{scene.shown}: reference.theta_f_deg"
        )
    except UserError as exc:
        raise UserError(f"{exc}; recompute it with: aros-bench reference {scene.shown}") from None


def resolve_instance(
    scene: Scene, part: str, dt: float | None, theta_f_deg: Sequence[float] | None = None
) -> Instance:
    """Instance for a part of a scene; Pb takes θf from --theta-f-deg or the scene's [reference]."""
    if part == "a":
        if dt is not None:
            raise UserError(f"--dt applies to Pb problems only, not to {problem_name(scene.name, 'a')}")
        if theta_f_deg is not None:
            raise UserError("--theta-f-deg applies to Pb problems only")
        return final_posture_instance(scene)
    if dt is None:
        raise UserError(f"{problem_name(scene.name, 'b')} needs --dt (e.g. --dt 0.05)")
    grid = time_grid(dt)
    if theta_f_deg is not None:
        theta_f = check_final_posture(scene, scene.robot.from_degrees(theta_f_deg), "--theta-f-deg")
    else:
        reference = reference_posture(scene)
        if reference is None:
            raise UserError(
                f"{problem_name(scene.name, 'b')} needs θf: {scene.shown} has no [reference]; "
                "give --theta-f-deg"
            )
        theta_f = reference
    return bounce_posture_instance(scene, grid, theta_f)


def paper_instances() -> list[tuple[Scene, str, float | None]]:
    """(scene, part, Δ) of the paper's Tables 1–2: Pa once, Pb at each of the three Δ."""
    listing: list[tuple[Scene, str, float | None]] = []
    for name in PAPER_SCENES:
        scene, _ = resolve_scene(f"{name}a", None, None)
        listing.append((scene, "a", None))
        listing.extend((scene, "b", dt) for dt in PAPER_DTS)
    return listing


def problem_listing() -> list[dict]:
    rows = []
    for scene, part, dt in paper_instances():
        if part == "b" and dt is not None and scene.reference is None:
            # M and n_vars do not depend on θf; until the scene has its [reference],
            # count them on a model that moves to the home posture.
            instance = bounce_posture_instance(scene, time_grid(dt), scene.robot.theta_home_rad)
        else:
            instance = resolve_instance(scene, part, dt)
        n_vars, m = model_size(instance)
        rows.append(
            {
                "problem": instance.name,
                "part": part,
                "scene": scene.name,
                "dt": dt,
                "n_vars": n_vars,
                "M": m,
            }
        )
    return rows
