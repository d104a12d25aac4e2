"""A joint's frame over any number type: its fixed transform, then its motion (frames.Frame)."""

from __future__ import annotations

from .data import Joint
from .frames import Frame, MathOps, Scalar, add, const_cos, const_sin, is_number, mul, neg

COORDINATE_AXES = {(1.0, 0.0, 0.0): 0, (0.0, 1.0, 0.0): 1, (0.0, 0.0, 1.0): 2}


def _trig(ops: MathOps, angle: Scalar) -> tuple[Scalar, Scalar]:
    if is_number(angle):
        return const_cos(angle), const_sin(angle)
    return ops.cos(angle), ops.sin(angle)


def axis_rotation(ops: MathOps, axis: tuple[float, float, float], angle: Scalar) -> tuple:
    """Rows of the rotation by `angle` (rad) about a unit axis: written entry by entry for ±x, ±y,
    ±z (so that a z turn is exactly modified DH's), by Rodrigues' formula otherwise."""
    c, s = _trig(ops, angle)
    sign = 1.0
    index = COORDINATE_AXES.get(axis)
    if index is None:
        flipped = tuple(-v + 0.0 for v in axis)
        index = COORDINATE_AXES.get(flipped)  # type: ignore[arg-type]
        sign = -1.0
    if index is not None:
        s = s if sign > 0 else neg(s)
        i, j = (index + 1) % 3, (index + 2) % 3
        rows: list[list[Scalar]] = [[0.0] * 3 for _ in range(3)]
        rows[index][index] = 1.0
        rows[i][i], rows[i][j], rows[j][i], rows[j][j] = c, neg(s), s, c
        return tuple(tuple(r) for r in rows)
    one_minus_c = add(1.0, neg(c))
    x, y, z = axis
    cross = ((0.0, -z, y), (z, 0.0, -x), (-y, x, 0.0))
    return tuple(
        tuple(
            add(c if a == b else 0.0, mul(one_minus_c, axis[a] * axis[b]), mul(cross[a][b], s))
            for b in range(3)
        )
        for a in range(3)
    )


def joint_frame(ops: MathOps, joint: Joint, q: Scalar) -> Frame:
    """The frame of `joint.link` in its parent link's frame, at joint value q (rad or mm)."""
    fixed = Frame(joint.rotation, joint.xyz_mm)
    if joint.kind == "fixed":
        return fixed
    if joint.kind == "revolute":
        return fixed.compose(Frame(axis_rotation(ops, joint.axis, q), (0.0, 0.0, 0.0)))
    identity = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    return fixed.compose(Frame(identity, tuple(mul(a, q) for a in joint.axis)))
