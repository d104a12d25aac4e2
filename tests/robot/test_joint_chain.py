"""ARoS written as a joint chain (fixed transform, then a turn about z) is today's modified DH."""

import math

import numpy as np
from support import reference_fk
from support.postures import random_postures

from aros_bench.robot.frames import constant_frame, modified_dh
from aros_bench.robot.kinematics import NUMPY, posture
from aros_bench.robot.levers import point_chain

COUNT = 1000


def as_arrays(frame):
    """(R 3×3×COUNT, p 3×COUNT) of a frame whose entries are numbers or arrays over postures."""
    R = np.array([[np.broadcast_to(v, COUNT) for v in row] for row in frame.R], dtype=float)
    return R, np.array([np.broadcast_to(v, COUNT) for v in frame.p], dtype=float)


def test_chain_equals_modified_dh_at_1000_postures(robot):
    thetas = random_postures(robot, COUNT, seed=26)
    chain = posture(robot, list(thetas.T))
    numbers = reference_fk.dh_numbers(robot)  # read from the file, not from the loaded chain
    frame = constant_frame(robot.base_rotation, robot.base_origin_mm)
    dh = [frame]
    for i in range(7):
        frame = frame.compose(
            modified_dh(NUMPY, numbers.alpha_rad[i], numbers.a_mm[i], thetas[:, i], numbers.d_mm[i])
        )
        dh.append(frame)
    assert len(chain.arm) == len(dh)
    for ours, theirs in zip(chain.arm, dh, strict=True):
        for mine, other in zip(as_arrays(ours), as_arrays(theirs), strict=True):
            np.testing.assert_allclose(mine, other, rtol=0, atol=1e-12)
    for k, theta in enumerate(thetas[:100]):
        centres = np.array([[np.asarray(v)[k] for v in c] for c, _ in chain.spheres], dtype=float)
        np.testing.assert_allclose(centres, reference_fk.spheres(robot, theta), rtol=0, atol=1e-9)


def test_levers_are_the_dh_link_lengths(robot):
    numbers = reference_fk.dh_numbers(robot)
    lengths = [math.hypot(a, d) for a, d in zip(numbers.a_mm, numbers.d_mm, strict=True)]
    for point, frame in (("shoulder", 1), ("elbow", 3), ("wrist", 5), ("hand", 7)):
        chain = point_chain(robot, point)
        assert [r.lever_mm for r in chain] == [sum(lengths[i:frame]) for i in range(1, frame + 1)]
        assert [r.joint for r in chain] == list(range(frame))
