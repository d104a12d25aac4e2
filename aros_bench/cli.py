"""The aros-bench command line: parse, call one function per command, print."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import click

from .errors import UserError


def emit_json(rows: list[dict]) -> None:
    for row in rows:
        click.echo(json.dumps(row, allow_nan=False))


def emit_table(rows: list[dict], columns: list[str]) -> None:
    cells = [[("" if r[c] is None else str(r[c])) for c in columns] for r in rows]
    widths = [max(len(c), *(len(row[i]) for row in cells)) for i, c in enumerate(columns)]
    click.echo("  ".join(c.ljust(w) for c, w in zip(columns, widths, strict=True)).rstrip())
    for row in cells:
        click.echo("  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip())


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="aros-bench")
def cli() -> None:
    """Human-like reach-to-grasp movements of ARoS as an optimization benchmark."""


@cli.command("list")
@click.argument("what", type=click.Choice(["problems", "solvers"]))
@click.option("--json", "as_json", is_flag=True, help="JSON lines on stdout.")
def list_command(what: str, as_json: bool) -> None:
    """List the problem instances (with n_vars and M) or the solvers."""
    if what == "problems":
        from .listing import problem_listing

        rows = problem_listing()
        columns = ["problem", "part", "scene", "dt", "n_vars", "M"]
    else:
        raise UserError("list solvers: no solver plugins are registered yet")
    if as_json:
        emit_json(rows)
    else:
        emit_table(rows, columns)


def problem_options(func):
    """--problem | --scene FILE --part a|b, and --dt / --theta-f-deg."""
    func = click.option(
        "--theta-f-deg",
        "theta_f_deg",
        type=str,
        default=None,
        help="Pb only: the final posture θf, 11 comma-separated angles (deg).",
    )(func)
    func = click.option("--dt", type=float, default=None, help="Pb only: time step Δ (T = 1).")(func)
    func = click.option(
        "--part",
        type=click.Choice(["a", "b"]),
        default=None,
        help="With --scene: a (final posture) or b (bounce posture).",
    )(func)
    func = click.option(
        "--scene", "scene_file", type=click.Path(path_type=Path), default=None, help="A scene TOML file."
    )(func)
    func = click.option("--problem", default=None, help="P1a … P4b.")(func)
    return func


def parse_angles(text: str | None) -> list[float] | None:
    if text is None:
        return None
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise UserError(f"--theta-f-deg: expected 11 numbers, got {text!r}") from None
    if len(values) != 11:
        raise UserError(f"--theta-f-deg: expected 11 numbers, got {len(values)}")
    return values


@cli.command("export")
@problem_options
@click.option("--format", "fmt", type=click.Choice(["nl", "gms"]), required=True)
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Output file.")
def export_command(problem, scene_file, part, dt, theta_f_deg, fmt, out) -> None:
    """Write the full model as AMPL .nl (with .row/.col) or GAMS .gms, for NEOS as the paper did."""
    from .export import default_export_name, write_model
    from .models.catalog import resolve_instance, resolve_scene
    from .models.pyomo_model import build_model

    scene, part = resolve_scene(problem, scene_file, part)
    instance = resolve_instance(scene, part, dt, parse_angles(theta_f_deg))
    target = out or Path(default_export_name(instance.name, dt, fmt))
    problem_model = build_model(instance)
    for path in write_model(problem_model.model, target, fmt):
        click.echo(str(path), err=True)


RUN_COLUMNS = [
    "problem",
    "dt",
    "M",
    "solver",
    "start",
    "status",
    "objective",
    "cpu_s",
    "max_violation",
    "collision_free",
]


def _cell(record: dict, key: str) -> str | None:
    value = record.get(key)
    if value is None:
        return None
    if key == "objective":
        return f"{value:.6f}"
    if key == "cpu_s":
        return f"{value:.3f}"
    if key == "max_violation":
        return f"{value:.1e}"
    return str(value)


@cli.command("run")
@problem_options
@click.option("--solver", "solvers", multiple=True, help="Solver name (repeatable); 'all' = every available.")
@click.option("--starts", type=int, default=1, show_default=True, help="Deterministic multi-start count.")
@click.option("--option", "options", multiple=True, help="SOLVER.KEY=VALUE (repeatable).")
@click.option(
    "--time-limit", "time_limit", type=float, default=60.0, show_default=True, help="Per solve, seconds."
)
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    default=None,
    help="Output directory (default results/runs/<UTC timestamp>).",
)
@click.option("--json", "as_json", is_flag=True, help="One JSON record per solve on stdout.")
def run_command(
    problem, scene_file, part, dt, theta_f_deg, solvers, starts, options, time_limit, out, as_json
) -> None:
    """Solve one problem with one or more solvers; every answer is checked independently."""
    from .options import parse_options
    from .run import RunRequest, execute

    request = RunRequest(
        problem=problem,
        scene_file=scene_file,
        part=part,
        dt=dt,
        solvers=solvers,
        starts=starts,
        options=parse_options(options),
        theta_f_deg=parse_angles(theta_f_deg),
        time_limit_s=time_limit,
        out_dir=out,
    )
    shown: list[dict] = []

    def emit(record) -> None:
        if as_json:
            click.echo(record.to_json())
        else:
            shown.append(json.loads(record.to_json()))
            click.echo(f"  {record.problem} {record.solver} start {record.start}: {record.status}", err=True)

    out_dir = execute(request, emit)
    if not as_json:
        emit_table([{k: _cell(r, k) for k in RUN_COLUMNS} for r in shown], RUN_COLUMNS)
    click.echo(f"records: {out_dir}", err=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point: bad input is one line on stderr and exit status 2, never a traceback."""
    try:
        cli.main(args=argv, prog_name="aros-bench", standalone_mode=False)
    except UserError as exc:
        click.echo(f"aros-bench: error: {exc}", err=True)
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("aros-bench: interrupted", err=True)
        return 130
    except click.ClickException as exc:
        click.echo(f"aros-bench: error: {exc.format_message()}", err=True)
        return 2
    except KeyboardInterrupt:
        click.echo("aros-bench: interrupted", err=True)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())


def run() -> None:
    sys.exit(main())
