"""A robot file of the chain form as text (what `aros-bench robot import` writes): deterministic,
every float by repr, so that the same URDF gives the same bytes."""

from __future__ import annotations

import json

from .urdf import JointPart, RobotParts

HEADER = """\
# {name}: written by `aros-bench robot import` from a URDF (see [provenance]); re-import rather
# than edit. Units: mm and rad. A joint translates by xyz_mm, turns by rpy_rad (R = Rz(yaw)
# Ry(pitch) Rx(roll), URDF's convention), then turns about (revolute) or slides along (prismatic)
# its axis; fixed joints only carry a link. A sphere's centre is in its link's frame.
# docs/model.md §13 describes the form; problems/README.md the rule that made the spheres.
"""


def _value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value + 0.0)
    if isinstance(value, int):
        return repr(float(value))
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"no TOML for {value!r}")


def _joint(table: str, joint: JointPart) -> list[str]:
    lines = [
        f"[[{table}]]",
        f"name = {_value(joint.name)}",
        f"link = {_value(joint.link)}",
        f"type = {_value(joint.kind)}",
        f"xyz_mm = {_value(joint.xyz_mm)}",
        f"rpy_rad = {_value(joint.rpy_rad)}",
    ]
    if joint.limits is not None:
        unit = "rad" if joint.kind == "revolute" else "mm"
        lines.append(f"axis = {_value(joint.axis)}")
        lines += [
            f"{k}_{unit} = {_value(v)}" for k, v in zip(("min", "max", "home"), joint.limits, strict=True)
        ]
    return [*lines, ""]


def robot_toml(parts: RobotParts) -> str:
    out = [HEADER.format(name=parts.name)]
    out += [f"name = {_value(parts.name)}", f"description = {_value(parts.description)}", ""]
    out += ["[provenance]", *(f"{k} = {_value(v)}" for k, v in parts.provenance.items()), ""]
    out += [
        "[base]",
        "# World -> the base link's frame: the robot stands at the world origin.",
        "origin_mm = [0.0, 0.0, 0.0]",
        "x_axis = [1.0, 0.0, 0.0]",
        "y_axis = [0.0, 1.0, 0.0]",
        "z_axis = [0.0, 0.0, 1.0]",
        "",
        "[arm]",
        f"base_link = {_value(parts.base_link)}",
        *(f"{k} = {_value(v)}" for k, v in parts.points.items()),
        "",
    ]
    for joint in parts.joints:
        out += _joint("arm.joints", joint)
    out += ["[hand]", f"kind = {_value(parts.hand_kind)}"]
    if parts.hand_kind == "parallel":
        out += [f"mount = {_value(parts.mount)}", ""]
        for finger in parts.fingers:
            out += _joint("hand.fingers", finger)
    else:
        barrett = dict(parts.barrett)
        finger_spheres = barrett.pop("spheres")
        out += [f"{k} = {_value(v)}" for k, v in barrett.items()] + [""]
        for sphere in finger_spheres:
            out += ["[[hand.spheres]]", *(f"{k} = {_value(v)}" for k, v in sphere.items()), ""]
    for sphere in parts.spheres:
        out += [
            "[[spheres]]",
            f"link = {_value(sphere.link)}",
            f"centre_mm = {_value(sphere.centre_mm)}",
            f"radius_mm = {_value(sphere.radius_mm)}",
            "",
        ]
    return "\n".join(out).rstrip("\n") + "\n"
