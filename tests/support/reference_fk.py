"""A second forward kinematics for tests only: plain 4×4 homogeneous matrices, written apart
from aros_bench.robot (it reads the same robot file but shares no code with the generic chain)."""

from __future__ import annotations

import tomllib
from types import SimpleNamespace

import numpy as np


def dh_numbers(robot):
    """The robot file's modified-DH and Barrett numbers, read from the file itself (rad, mm)."""
    data = tomllib.loads(robot.source.read_text())
    arm, hand = data["arm"], data["hand"]
    return SimpleNamespace(
        alpha_rad=np.radians(arm["alpha_deg"]),
        a_mm=arm["a_mm"],
        d_mm=arm["d_mm"],
        phi2_rad=np.radians(hand["phi2_deg"]),
        phi3_rad=np.radians(hand["phi3_deg"]),
        **{k: hand[k] for k in ("Aw_mm", "A1_mm", "A2_mm", "A3_mm", "D3_mm", "finger_r", "finger_j")},
    )


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def dh(alpha, a, theta, d):
    return rot_x(alpha) @ trans(a, 0, 0) @ rot_z(theta) @ trans(0, 0, d)


def arm(robot, theta):
    """World transforms of frames 0..7."""
    T = np.eye(4)
    T[:3, :3] = np.array(robot.base_rotation)
    T[:3, 3] = robot.base_origin_mm
    out = [T]
    dh_robot = dh_numbers(robot)
    for i in range(7):
        T = T @ dh(dh_robot.alpha_rad[i], dh_robot.a_mm[i], theta[i], dh_robot.d_mm[i])
        out.append(T)
    return out


def finger(robot, hand, theta, k):
    """Knuckle, distal and tip points of finger k (1..3), world mm."""
    robot = dh_numbers(robot)
    r, j = robot.finger_r[k - 1], robot.finger_j[k - 1]
    q = theta[7 + k]
    T1 = hand @ dh(0.0, r * robot.Aw_mm, r * theta[7] - np.pi / 2 * j, 0.0)
    T2 = T1 @ dh(np.pi / 2, robot.A1_mm, q + robot.phi2_rad, 0.0)
    T3 = T2 @ dh(0.0, robot.A2_mm, q / 3 + robot.phi3_rad, 0.0)
    T4 = T3 @ dh(-np.pi / 2, robot.A3_mm, 0.0, robot.D3_mm)
    return T2[:3, 3], T3[:3, 3], T4[:3, 3]


def spheres(robot, theta):
    """The 21 sphere centres of docs/model.md §3, spelled out."""
    T = arm(robot, theta)
    S, E, W, H = T[1][:3, 3], T[3][:3, 3], T[5][:3, 3], T[7][:3, 3]
    centres = [(S + E) / 2, E, (E + W) / 2, W, W + 0.45 * (H - W), W + 0.75 * (H - W)]
    for k in (1, 2, 3):
        K, D, P = finger(robot, T[7], theta, k)
        centres += [K, (K + D) / 2, D, (D + P) / 2, P]
    return np.array(centres)
