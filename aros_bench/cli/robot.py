"""`aros-bench robot import|list`: robot files from a URDF, and the robot files there are.

- `import URDF --tool LINK --hand barrett|parallel [--spheres FILE] --out FILE`: URDF is a file or
  a package-relative path (example-robot-data/robots/panda_description/urdf/panda_collision.urdf);
  the chain runs from its root link to LINK; `--spheres` takes the collision shapes from another URDF
  of the same robot. The file keeps its provenance; the same URDF always gives the same bytes.
- `list`: the packaged robot files (problems/*.toml with a [base]), one line each.
"""

from __future__ import annotations

from pathlib import Path

import click

HANDS = ("barrett", "parallel")


@click.group("robot")
def robot_command() -> None:
    """Robot files: import one from a URDF, list the packaged ones."""


def import_command_line(urdf: str, tool: str, hand: str, spheres: str | None) -> str:
    """The command, without --out, as the robot file's provenance records it."""
    extra = f" --spheres {spheres}" if spheres else ""
    return f"aros-bench robot import {urdf} --tool {tool} --hand {hand}{extra}"


@robot_command.command("import")
@click.argument("urdf")
@click.option("--tool", required=True, help="The tool link: the arm's chain runs from the URDF's root to it.")
@click.option("--hand", type=click.Choice(HANDS), required=True, help="The hand's kind.")
@click.option("--spheres", help="A URDF (file or package-relative) whose collision shapes give the spheres.")
@click.option("--out", type=click.Path(path_type=Path), required=True, help="The robot TOML to write.")
def import_command(urdf: str, tool: str, hand: str, spheres: str | None, out: Path) -> None:
    """Write a robot file (chain form, mm and rad) from a URDF's joints and collision shapes."""
    from ..robot.robot_file import load_robot
    from ..robot.robot_toml import robot_toml
    from ..robot.urdf import urdf_parts
    from ..robot.urdf_source import resolve_urdf

    path, provenance = resolve_urdf(urdf)
    sphere_path = resolve_urdf(spheres)[0] if spheres else None
    parts = urdf_parts(path, tool, hand, sphere_path)
    package = f"{provenance['package']} {provenance['version']}: " if "package" in provenance else ""
    parts.description = f"{parts.name} from {package}{provenance['file']}"
    parts.provenance = {
        **provenance,
        "command": import_command_line(urdf, tool, hand, spheres),
        **parts.provenance,
    }
    out.write_text(robot_toml(parts), encoding="utf-8")
    robot = load_robot(out)  # what was written reads back, or the writer is wrong
    click.echo(
        f"wrote {out}: {robot.name}, {robot.n_arm} arm joints + {robot.hand.kind} hand, "
        f"{robot.n_spheres} spheres",
        err=True,
    )


@robot_command.command("list")
def list_command() -> None:
    """The packaged robot files: name, joints, hand, spheres, where from."""
    from .. import problems_dir
    from ..robot.robot_file import is_robot_file, load_robot

    for path in sorted(p for p in problems_dir().glob("*.toml") if is_robot_file(p)):
        robot = load_robot(path)
        origin = dict(robot.provenance)
        source = (
            " ".join(v for v in (origin.get("package"), origin.get("version")) if v)
            or "identified (docs/model.md)"
        )
        static = f" (+{len(robot.static_spheres)} that no joint moves)" if robot.static_spheres else ""
        click.echo(
            f"{robot.name:<8} {path.name:<12} {robot.n_arm} arm joints + {robot.hand.kind} hand "
            f"({robot.n_joints} joints), {robot.n_spheres} spheres{static}, from {source}"
        )
