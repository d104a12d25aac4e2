"""The `plot` and `report` commands (registered in cli/app.py).

- `aros-bench plot (--problem P1b | --scene FILE --part b) --dt 0.05 [--solver ipopt] [--run DIR]
  [--out DIR] [--theta-f-deg ...]`: the three motion figures of figures.py (scene in 3-D from two
  viewpoints, joint angles, hand speed), PNG and PDF each, into --out (default `results/figures/`,
  beside the git-ignored runs; the directory is made if missing). File names:
  `<problem>_dt<Δ>_[adaptive_]<solver>_{scene,joints,speed,margins}.{png,pdf}`. `--grid adaptive`
  draws an adaptive record (or solve), its working set's instants marked on the margins.
  With --run DIR the point is that of DIR's record of (problem, Δ, solver) at start 0, repeat 0, made
  with the same scene file (sha256); its θf is the record's, so --theta-f-deg is refused there.
  Without --run the problem is solved once, as `aros-bench run` would (θf from --theta-f-deg or the
  scene's [reference], time limit 60 s, the solver's log in a temporary directory), and not recorded.
  A point that is not `optimal` is still drawn; its status is in the figures' titles.
  Only Pb has a motion: a Pa problem is bad input.
- `aros-bench report RUN [--out FILE]`: page.write_report (default page RUN/report.md, an HTML twin
  beside it, figures in `<stem>-figures/`).

Bad input raises UserError (one line on stderr, exit 2, from cli.app.main).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import click

from ..errors import UserError
from .options import kept_records, parse_angles, path_option, problem_options, record_filters

DEFAULT_FIGURES_DIR = Path("results") / "figures"
TIME_LIMIT_S = 60.0


def _label(solver: str, status: str | None) -> str:
    from ..judge.status import Status

    return solver if status == Status.OPTIMAL else f"{solver} ({status})"


@click.command("plot")
@problem_options
@click.option("--solver", default="ipopt", show_default=True, help="Whose point to draw.")
@path_option(
    "--run",
    "run_dir",
    help="Take the point from this run directory's record (start 0, repeat 0); else solve once.",
)
@path_option("--out", help=f"Output directory (default {DEFAULT_FIGURES_DIR}).")
@click.option(
    "--grid",
    type=click.Choice(["fixed", "adaptive"]),
    default="fixed",
    show_default=True,
    help="The record's (or the solve's) grid; adaptive starts from --dt (default 0.1).",
)
def plot_command(problem, scene_file, part, dt, theta_f_deg, solver, run_dir, out, grid) -> None:
    """Figures of one Pb motion: the scene in 3-D, the joint angles, the hand speed and the clearance
    margins over τ (PNG and PDF)."""
    import numpy as np

    from ..judge.record_view import instance_label
    from ..judge.status import Status
    from ..models.catalog import resolve_scene
    from ..models.feasibility import objective_value
    from ..problem.instance import problem_name
    from ..problem.motion import time_grid
    from ..report.figures import figure_stem, motion_figures
    from ..report.motion import dense_summary, motion

    if out is not None and out.exists() and not out.is_dir():
        raise UserError(f"--out {out} exists and is not a directory")
    if run_dir is not None and not run_dir.is_dir():
        raise UserError(f"--run: no run directory {run_dir}")
    scene, part = resolve_scene(problem, scene_file, part)
    if part != "b":
        pa, pb = problem_name(scene.name, "a"), problem_name(scene.name, "b")
        raise UserError(f"plot draws a Pb motion; {pa} has none (use {pb} or --part b)")
    if dt is None and grid == "adaptive":
        dt = 0.1
    if dt is None:
        raise UserError(f"{problem_name(scene.name, 'b')} needs --dt (e.g. --dt 0.05)")
    time_grid(dt)  # an invalid Δ is bad input before anything is read or solved

    if run_dir is not None:
        from ..report.lookup import find_record, record_instance
        from ..store.reading import read_run_records

        if theta_f_deg is not None:
            raise UserError("--theta-f-deg goes without --run: the record holds its own θf")
        records = read_run_records(run_dir)
        found = find_record(records, problem_name(scene.name, "b"), scene.sha256, dt, solver, grid)
        instance, theta_b = record_instance(found)
        status, working = found.get("status"), found.get("working_set")
    else:
        from ..judge.reference import problem_instance
        from ..judge.solve import new_run_id, solve_one
        from ..nlp.prepared import prepare
        from ..solvers import registry

        registry.get(solver)  # an unknown solver is bad input
        instance = problem_instance(scene, "b", dt, parse_angles(theta_f_deg))
        prepared = prepare(instance)
        with tempfile.TemporaryDirectory(prefix="aros-bench-plot-") as logs:
            record = solve_one(
                prepared, solver, None, TIME_LIMIT_S, new_run_id(), log_dir=Path(logs), grid=grid
            )
        if record.status == Status.NOT_INSTALLED:
            raise UserError(f"solver {solver} is not available here: {record.message}")
        if record.x is None:
            raise UserError(
                f"{solver} returned no point for {instance_label((instance.name, dt, grid))} "
                f"(status {record.status}{': ' + record.message if record.message else ''})"
            )
        theta_b = np.asarray(record.x, dtype=float)
        status, working = record.status, record.working_set

    data = motion(instance, theta_b)
    label = _label(solver, status)
    stem = figure_stem(instance, f"adaptive_{label}" if grid == "adaptive" else label)
    label += " (adaptive grid)" if grid == "adaptive" else ""
    paths = motion_figures(
        instance, theta_b, label, out or DEFAULT_FIGURES_DIR, stem=stem, data=data, working=working
    )
    objective = objective_value(instance, theta_b)
    summary = dense_summary(data.dense)
    shown = instance_label((instance.name, dt, grid))
    click.echo(f"{shown} {solver}: {status}, objective {objective:.6f}; {summary}", err=True)
    for files in paths.values():
        for path in files:
            click.echo(str(path), err=True)


@click.command("report")
@click.argument("run_dir", type=click.Path(path_type=Path))
@path_option(
    "--out", help="The Markdown page (default RUN/report.md); the HTML and <stem>-figures/ go beside it."
)
@click.option("--force", is_flag=True, help="Overwrite an existing --out page (and its HTML).")
@click.option("--no-figures", "no_figures", is_flag=True, help="Tables and text only, no figures (seconds).")
@record_filters
def report_command(run_dir, out, force, no_figures, only_problems, only_solvers) -> None:
    """One Markdown page (and HTML) of a run: what it is (machine, packages); Tables 1–2; where each
    solver's CPU goes; performance profiles of CPU time and objectives relative to the best; the
    shifted geometric mean of CPU; Table 4 (several starts or perturbed copies); Table 3 (adaptive
    or certified records); and per Pb instance its best motion: the scene in 3-D, the joint angles,
    the hand speed and the clearance margins over τ."""
    from ..report.page import write_report
    from ..store.targets import check_target

    if out is not None:
        defaults = [Path(run_dir) / "report.md", Path(run_dir) / "report.html"]
        for target in (Path(out), Path(out).with_suffix(".html")):
            check_target(target, force=force, own_defaults=defaults, run_dir=run_dir)
    paths = write_report(
        run_dir,
        out,
        draw=not no_figures,
        keep=lambda records: kept_records(records, only_problems, only_solvers),
    )
    click.echo(f"{paths[0]}", err=True)
    click.echo(f"{paths[1]}", err=True)
    click.echo(f"{len(paths) - 2} figure files in {paths[0].parent / (paths[0].stem + '-figures')}", err=True)
