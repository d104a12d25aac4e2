"""`aros-bench verify-point`: judge a solution found elsewhere; print its record, write nothing."""

from __future__ import annotations

import click

from ..errors import UserError
from .options import parse_angles, path_option, problem_options


@click.command("verify-point")
@problem_options
@path_option("--sol", "sol_file", help="An AMPL .sol (text format) answering the .nl of `aros-bench export`.")
@path_option(
    "--col",
    "col_file",
    help="With --sol: the .col names of that .nl (default: the .sol's name with suffix .col).",
)
@path_option(
    "--x",
    "x_file",
    help="Joint values (rad; a slide's mm): all (ARoS 11), or the free ones (ARoS Pa 7, Pb 10) in joint "
    "order; '#' comments.",
)
@click.option("--solver-name", default=None, help="Record the solver as outside:NAME (default: outside).")
@click.option("--json", "as_json", is_flag=True, help="The record as one JSON line on stdout.")
def verify_point_command(
    problem, scene_file, part, dt, theta_f_deg, sol_file, col_file, x_file, solver_name, as_json
) -> None:
    """Judge an outside solution with the checks of every solve and print the record it would get.

    Exit 0 when the point is feasible (Pb: and collision-free on the dense check), 1 when it is
    judged and fails, 2 for bad input. No file is written.
    """
    from ..judge.outside_point import (
        judge_outside,
        read_sol_answer,
        read_x_file,
        sol_point,
        solver_label,
        summary,
        x_point,
    )
    from ..judge.reference import problem_instance
    from ..models.catalog import resolve_scene
    from ..nlp.prepared import prepare

    if (sol_file is None) == (x_file is None):
        raise UserError("give either --sol FILE (an AMPL .sol) or --x FILE (joint angles in rad)")
    if col_file is not None and sol_file is None:
        raise UserError("--col goes with --sol")
    solver = solver_label(solver_name)
    # the input file is read first: its mistakes are found before any model is built (or solved)
    answer = read_sol_answer(sol_file, col_file) if sol_file is not None else None
    values = read_x_file(x_file) if x_file is not None else None
    scene, part = resolve_scene(problem, scene_file, part)
    instance = problem_instance(scene, part, dt, parse_angles(theta_f_deg))  # θf as `export` takes it
    if answer is not None:
        prepared = prepare(instance)  # the .col names are matched against the model's variables
        point = sol_point(answer, prepared.problem, f"--sol {sol_file}")
    else:
        point = x_point(values or [], instance, f"--x {x_file}")
        prepared = prepare(instance)
    record, passed = judge_outside(prepared, point, solver)
    if as_json:
        click.echo(record.to_json())
    else:
        for line in summary(record, passed, sliding=bool(instance.scene.robot.prismatic.any())):
            click.echo(line)
    if not passed:
        raise SystemExit(1)
