"""Random postures within a robot's joint limits."""

import numpy as np


def random_postures(robot, count: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.theta_min_rad, robot.theta_max_rad, size=(count, robot.n_joints))
