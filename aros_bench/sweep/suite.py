"""`aros-bench scenes generate`: a suite of random scenes (problem/generate.py draws them), each
kept only when the reference Pa solve finds an optimal final posture θf, which becomes the scene's
[reference]. Deterministic for a seed: one numpy Generator draws the candidates in sequence, and
the files carry no timestamps. Nothing is written until all N scenes are kept and checked."""

from __future__ import annotations

import re
import shutil
import tempfile
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib.metadata import version
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..judge.independent import ends_violated
from ..judge.reference import reference_final_posture, reference_table, replace_reference
from ..models.catalog import resolve_scene
from ..models.feasibility import objective_value
from ..problem.generate import ROBOT, WORKSPACES, Candidate, draw_candidate, geometry_defect, scene_text
from ..problem.instance import bounce_posture_instance, final_posture_instance
from ..problem.motion import time_grid
from ..problem.scene import load_scene
from ..robot.robot_file import load_robot, robot_file
from ..store.files import write_text_atomic

MAX_SCENES = 10_000  # more is a typo, not a suite
CANDIDATES_PER_SCENE = 20  # the cap: at most this many candidates per scene asked for
SCENE_FILE = re.compile(r"^s\d+\.toml$")  # the files a suite consists of (--force replaces them)
README = "README.md"
CHECK_DT = 0.1  # the grid of the Pb instance that ends_violated looks at (only τ = 0, 1 matter)

# reasons a candidate is rejected after drawing (problem/generate.py has the geometric ones)
NOT_A_SCENE = "not a valid scene"
START_TOO_CLOSE = "start posture too close to an obstacle"
NO_POSTURE = "no optimal final posture"
END_IN_TARGET = "final posture inside the target"


@dataclass(frozen=True)
class KeptScene:
    name: str  # S000 …
    file_name: str  # s000.toml …
    text: str  # the whole file, [reference] included
    candidate: Candidate
    objective: float  # the reference Pa objective, rad²


@dataclass
class Suite:
    count: int
    seed: int
    robot: str = ROBOT
    scenes: list[KeptScene] = field(default_factory=list)
    rejected: Counter[str] = field(default_factory=Counter)

    @property
    def candidates(self) -> int:
        return len(self.scenes) + sum(self.rejected.values())

    def summary(self, out_dir: Path | str) -> str:
        """'50 scenes written to DIR; 23 candidates rejected: 15 no optimal final posture, …'."""
        rejected = sum(self.rejected.values())
        why = (
            f"{plural(rejected, 'candidate')} rejected: {self.rejections()}" if rejected else "none rejected"
        )
        return f"{plural(len(self.scenes), 'scene')} written to {out_dir}; {why}"

    def rejections(self) -> str:
        """'15 no optimal final posture, 8 start posture too close to an obstacle' (most first)."""
        ordered = sorted(self.rejected.items(), key=lambda item: (-item[1], item[0]))
        return ", ".join(f"{n} {reason}" for reason, n in ordered)


def plural(count: int, word: str) -> str:
    return f"{count} {word}{'' if count == 1 else 's'}"


def check_request(count: int, seed: int, out_dir: Path, force: bool, robot: str = ROBOT) -> None:
    """Bad input, before anything is drawn or solved: a count outside 1 … MAX_SCENES, a negative
    seed, a robot without a workspace to draw in, an --out that is a file, not empty (without
    --force) or not writable."""
    if robot not in WORKSPACES:
        raise UserError(f"--robot {robot!r}: scenes are drawn for {', '.join(WORKSPACES)}")
    if not 1 <= count <= MAX_SCENES:
        raise UserError(f"--n must be between 1 and {MAX_SCENES:,}, got {count}")
    if seed < 0:
        raise UserError(f"--seed must be 0 or more, got {seed}")
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise UserError(f"--out {out_dir}: is a file, not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()) and not force:
        raise UserError(f"--out {out_dir}: not empty; add --force to replace the scenes there")
    existing = next(p for p in (out_dir, *out_dir.absolute().parents) if p.exists())
    if not existing.is_dir():
        raise UserError(f"--out {out_dir}: {existing} is a file, not a folder")
    try:  # a nameless file that vanishes on close: nothing is left behind
        with tempfile.TemporaryFile(dir=existing):
            pass
    except OSError as exc:
        raise UserError(f"--out {out_dir}: {existing} is not writable ({exc.strerror or exc})") from None


def _judge(candidate: Candidate, name: str, path: Path) -> tuple[str, KeptScene | None]:
    """(reason, None) for a rejected candidate, ("", the scene) for a kept one; `path` is a scratch
    file beside the robot file the suite's folder will use."""
    text = scene_text(candidate, name)
    path.write_text(text, encoding="utf-8")
    try:
        scene = load_scene(path)
        at_home = bounce_posture_instance(scene, time_grid(CHECK_DT), scene.robot.theta_home_rad)
    except UserError:
        return NOT_A_SCENE, None
    if ends_violated(at_home):  # targets end at x ≤ −420 mm, the home fingers at x ≈ −333 mm
        return START_TOO_CLOSE, None
    solve = reference_final_posture(scene, f"--scene {path.name} --part a")
    if solve.theta_f_rad is None:
        return NO_POSTURE, None
    if ends_violated(bounce_posture_instance(scene, time_grid(CHECK_DT), solve.theta_f_rad)):
        return END_IN_TARGET, None
    final = replace_reference(
        text, reference_table(solve.theta_f_rad, solve.obtained, list(scene.robot.prismatic))
    )
    path.write_text(final, encoding="utf-8")
    try:
        scene, _ = resolve_scene(None, path, "b")  # the loader's own check of [reference]
    except UserError:
        return NOT_A_SCENE, None
    if scene.reference is None:
        return NOT_A_SCENE, None
    objective = objective_value(final_posture_instance(scene), scene.reference.theta_f_rad)
    return "", KeptScene(name, path.name, final, candidate, objective)


def draw_suite(
    count: int,
    seed: int,
    out_dir: Path,
    progress: Callable[[str], None] | None = None,
    robot_name: str = ROBOT,
) -> Suite:
    """Draw candidates from numpy.random.default_rng(seed) until `count` are kept (at most
    CANDIDATES_PER_SCENE · count of them, else UserError); writes nothing in `out_dir`."""
    suite = Suite(count, seed, robot_name)
    workspace = WORKSPACES[robot_name]
    rng = np.random.default_rng(seed)
    width = max(3, len(str(count - 1)))
    robot_path = robot_file(robot_name, Path(out_dir))  # the robot the suite's files will load
    robot = load_robot(robot_path)
    with tempfile.TemporaryDirectory(prefix="aros-bench-suite-") as scratch:
        shutil.copyfile(robot_path, Path(scratch) / f"{robot_name}.toml")
        while len(suite.scenes) < count:
            if suite.candidates >= CANDIDATES_PER_SCENE * count:
                raise UserError(
                    f"stopped after {suite.candidates} candidates with {len(suite.scenes)} of {count} "
                    f"scenes kept ({suite.rejections()}); nothing written"
                )
            candidate = draw_candidate(rng, seed, suite.candidates, workspace)
            number = f"{len(suite.scenes):0{width}d}"
            reason = geometry_defect(candidate, robot)
            kept = None
            if not reason:
                name = f"{workspace.prefix}{number}"
                reason, kept = _judge(candidate, name, Path(scratch) / f"s{number}.toml")
            if kept is None:
                suite.rejected[reason] += 1
                continue
            suite.scenes.append(kept)
            if progress is not None:
                progress(f"{kept.file_name}: candidate {candidate.index}, {candidate.summary}")
    return suite


def command_line(count: int, seed: int, out_dir: Path | str, robot: str = ROBOT) -> str:
    flag = "" if robot == ROBOT else f" --robot {robot}"
    return f"aros-bench scenes generate --n {count} --seed {seed}{flag} --out {out_dir}"


def readme_text(suite: Suite, out_dir: Path | str) -> str:
    """How the suite was made: the command, versions, counts and one line per scene."""
    versions = ", ".join(f"{p} {version(p)}" for p in ("aros-bench", "casadi", "numpy"))
    rejected = f"; {sum(suite.rejected.values())} rejected: {suite.rejections()}" if suite.rejected else ""
    lines = [
        "# Generated scenes",
        "",
        f"Made by `{command_line(suite.count, suite.seed, out_dir, suite.robot)}` ({versions}).",
        f"{plural(len(suite.scenes), 'scene')} kept of {plural(suite.candidates, 'candidate')} drawn from "
        f"numpy.random.default_rng({suite.seed}){rejected}.",
        "A candidate is kept when the reference Pa solve (ipopt, 16 starts) finds an optimal final",
        "posture θf, stored as the scene's `[reference]`; the distributions and the rule are in",
        'docs/harness.md, "Generated scenes".',
        "",
        "| file | scene | target | r, half-height (mm) | grip | closure | obstacles | candidate "
        "| Pa objective |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for kept in suite.scenes:
        c = kept.candidate
        size = f"{c.target.half_size_mm[0]:g}, {c.target.half_size_mm[2]:g}"
        lines.append(
            f"| {kept.file_name} | {kept.name} | {c.target.name} | {size} | {c.grip_type} "
            f"| {c.closure} | {len(c.obstacles)} | {c.index} | {kept.objective:.6f} |"
        )
    return "\n".join(lines) + "\n"


def write_suite(suite: Suite, out_dir: Path, shown: Path | str | None = None) -> None:
    """Each scene file and README.md, atomically; then the suite files of an earlier suite there
    (sNNN.toml) that this one does not have are removed. Other files are left alone."""
    out_dir = Path(out_dir)
    names = {kept.file_name for kept in suite.scenes}
    for kept in suite.scenes:
        write_text_atomic(out_dir / kept.file_name, kept.text)
    write_text_atomic(out_dir / README, readme_text(suite, out_dir if shown is None else shown))
    for stale in sorted(out_dir.iterdir()):
        if SCENE_FILE.match(stale.name) and stale.name not in names and stale.is_file():
            stale.unlink()
