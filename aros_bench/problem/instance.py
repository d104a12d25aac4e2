"""A problem instance: the data that defines one of P1a … P4b (or any scene's part a / b)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..robot.data import N_JOINTS, BarrettHand, Robot
from .grip import Grip, grip_geometry
from .motion import TimeGrid
from .scene import Scene

SPREAD_JOINT = 8  # ARoS's θ8, fixed at 0 in both parts
FINGER_JOINTS = (9, 10, 11)
JOINTS = tuple(range(1, N_JOINTS + 1))  # ARoS's; a robot's own: robot_joints(robot)
LIMITED_JOINTS = tuple(j for j in JOINTS if j != SPREAD_JOINT)  # ARoS's joints with limit rows


def robot_joints(robot: Robot) -> tuple[int, ...]:
    """Joints 1 … n of the robot's posture (arm, then hand)."""
    return tuple(range(1, robot.n_joints + 1))


def hand_joints(robot: Robot) -> tuple[int, ...]:
    return tuple(range(robot.n_arm + 1, robot.n_joints + 1))


def limited_joints(robot: Robot) -> tuple[int, ...]:
    """The joints with limit rows: all but a Barrett hand's spread (held at 0)."""
    if isinstance(robot.hand, BarrettHand):
        spread = robot.n_arm + 1
        return tuple(j for j in robot_joints(robot) if j != spread)
    return robot_joints(robot)


def problem_name(scene_name: str, part: str) -> str:
    """A scene's part as tables and file names show it: glued after a digit as the paper writes
    them (P1a, S000b), after "_" otherwise, so that a scene "mine" gives mine_a, not "minea"."""
    return f"{scene_name}{part}" if scene_name[-1:].isdigit() else f"{scene_name}_{part}"


@dataclass(frozen=True)
class Instance:
    scene: Scene
    part: str  # "a" (final posture) or "b" (bounce posture)
    grip: Grip
    grid: TimeGrid | None = None  # Pb only
    theta_f_rad: np.ndarray | None = None  # Pb only: the final posture it moves to

    @property
    def name(self) -> str:
        return problem_name(self.scene.name, self.part)

    @property
    def bounce_grid(self) -> TimeGrid:
        """Pb's time grid; ValueError for a Pa, which has none."""
        if self.grid is None:
            raise ValueError(f"{self.name} has no time grid: it is not a Pb")
        return self.grid

    @property
    def final_posture_rad(self) -> np.ndarray:
        """The θf a Pb moves to; ValueError for a Pa, which has none."""
        if self.theta_f_rad is None:
            raise ValueError(f"{self.name} has no final posture θf: it is not a Pb")
        return self.theta_f_rad

    @property
    def joints(self) -> tuple[int, ...]:
        return robot_joints(self.scene.robot)

    @property
    def limited_joints(self) -> tuple[int, ...]:
        return limited_joints(self.scene.robot)

    @property
    def coupled(self) -> tuple[tuple[int, int], ...]:
        """Pb's equality rows θb_j − θb_k = 0: a Barrett hand's F1 and F2 flex as one (eq. 10)."""
        robot = self.scene.robot
        if isinstance(robot.hand, BarrettHand):
            return ((robot.n_arm + 2, robot.n_arm + 3),)
        return ()

    @property
    def fixed(self) -> dict[int, float]:
        """Joints held fixed (Pyomo `fix`): Barrett: the spread at 0, in Pa the flexions at θ*
        (rad); parallel: in Pa the fingers' travel at s* (mm)."""
        robot = self.scene.robot
        hand = hand_joints(robot)
        if not isinstance(robot.hand, BarrettHand):
            return {j: self.grip.theta_star_rad for j in hand} if self.part == "a" else {}
        if self.part == "a":
            star = self.grip.theta_star_rad
            return {hand[0]: 0.0, **{j: star for j in hand[1:]}}
        return {hand[0]: 0.0}

    @property
    def free_joints(self) -> tuple[int, ...]:
        return tuple(j for j in self.joints if j not in self.fixed)

    @property
    def start_rad(self) -> np.ndarray:
        """θ0, with the fixed joints at their values (docs/model.md §7–8)."""
        start = self.scene.robot.theta_home_rad.copy()
        for j, value in self.fixed.items():
            start[j - 1] = value
        return start


def final_posture_instance(scene: Scene) -> Instance:
    return Instance(scene=scene, part="a", grip=grip_geometry(scene))


def bounce_posture_instance(scene: Scene, grid: TimeGrid, theta_f_rad: np.ndarray) -> Instance:
    theta_f = np.asarray(theta_f_rad, dtype=float)
    return Instance(scene=scene, part="b", grip=grip_geometry(scene), grid=grid, theta_f_rad=theta_f)
