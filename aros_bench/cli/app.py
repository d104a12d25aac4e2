"""The aros-bench command line: parse, call one function per command, print."""

from __future__ import annotations

import errno
import os
import signal
import sys
import warnings
from pathlib import Path

import click

from ..errors import UserError
from .cache import cache_command
from .compare import compare_command
from .options import kept_records, parse_angles, problem_options, record_filters
from .output import emit_json, emit_table
from .records import records_command
from .regress import regress_command
from .report import plot_command, report_command
from .robot import robot_command
from .scenes import scenes_command
from .solve import bench_command, reference_command, run_command
from .verify_point import verify_point_command


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="aros-bench")
def cli() -> None:
    """Human-like reach-to-grasp movements of ARoS as an optimization benchmark."""


COMMANDS = (
    run_command,
    bench_command,
    regress_command,
    reference_command,
    scenes_command,
    verify_point_command,
    plot_command,
    report_command,
    cache_command,
    compare_command,
    records_command,
    robot_command,
)
for command in COMMANDS:
    cli.add_command(command)


@cli.command("docs")
@click.argument("topic", required=False)
def docs_command(topic: str | None) -> None:
    """Print the reference shipped with the package: model, harness (no topic: list them)."""
    from .. import docs_dir

    topics = sorted(p.stem for p in docs_dir().glob("*.md"))
    if topic is None:
        for name in topics:
            click.echo(name)
        return
    if topic not in topics:
        raise UserError(f"unknown docs topic {topic!r}; the topics are: {', '.join(topics)}")
    click.echo((docs_dir() / f"{topic}.md").read_text(encoding="utf-8"), nl=False)


@cli.command("list")
@click.argument("what", type=click.Choice(["problems", "solvers", "runs"]))
@click.option("--json", "as_json", is_flag=True, help="JSON lines on stdout.")
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["plain", "markdown"]),
    default="plain",
    show_default=True,
    help="markdown: a Markdown table; for solvers, then each plugin's facts, options and status map.",
)
@click.option(
    "--under",
    type=click.Path(path_type=Path),
    default=Path("results"),
    show_default=True,
    help="runs: the folder searched (every folder below it holding records).",
)
def list_command(what: str, as_json: bool, fmt: str, under: Path) -> None:
    """List the problem instances (with n_vars and M), the solvers, or the runs under a folder."""
    if as_json and fmt != "plain":
        raise UserError("--json and --format markdown are two outputs: choose one")
    if what == "runs":
        from .runs import RUN_COLUMNS, run_rows

        rows, columns = run_rows(under), RUN_COLUMNS
    elif what == "problems":
        from ..models.catalog import problem_listing

        rows = problem_listing()
        columns = ["problem", "part", "scene", "dt", "n_vars", "M"]
    else:
        from ..solvers import registry

        rows = []
        for name in registry.names():
            solver = registry.get(name)
            ok, reason = solver.available()
            rows.append(
                {
                    "name": name,
                    "family": solver.family,
                    "available": ok,
                    "version": solver.version() if ok else None,
                    "reason": reason or None,
                }
            )
        columns = ["name", "family", "available", "version", "reason"]
        if fmt == "markdown":
            from ..solvers.describe import solvers_markdown

            click.echo(solvers_markdown(rows, registry.plugins()), nl=False)
            return
    if as_json:
        emit_json(rows)
    elif fmt == "markdown":
        from ..solvers.describe import listing_markdown

        click.echo(listing_markdown(rows, columns))
    else:
        emit_table(rows, columns)


@cli.command("export")
@problem_options
@click.option("--format", "fmt", type=click.Choice(["nl", "gms"]), required=True)
@click.option(
    "--form",
    type=click.Choice(["trig", "poly"]),  # store/records.py FORMS, which would load numpy here
    default="trig",
    show_default=True,
    help="poly: Pa lifted into a QCQP (sin, cos and the kinematics' products as variables; docs/global.md).",
)
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Output file.")
@click.option("--force", is_flag=True, help="Overwrite existing files.")
def export_command(problem, scene_file, part, dt, theta_f_deg, fmt, form, out, force) -> None:
    """Write the full model as AMPL .nl (with .row/.col) or GAMS .gms, for NEOS as the paper did."""
    from ..judge.reference import problem_instance
    from ..models.catalog import resolve_scene
    from ..models.export import default_export_name, write_model
    from ..models.lifted import build_poly_model
    from ..models.pyomo_model import build_model

    scene, part = resolve_scene(problem, scene_file, part)
    if form == "poly" and part != "a":
        raise UserError("--form poly is the lifted form of Pa only (--part a); Pb stays in the trig form")
    instance = problem_instance(scene, part, dt, parse_angles(theta_f_deg))
    name = instance.name if form == "trig" else f"{instance.name}_poly"
    target = out or Path(default_export_name(name, dt, fmt))
    problem_model = build_model(instance) if form == "trig" else build_poly_model(instance)
    from ..store.targets import check_target

    check_target(target, force=force)
    written = write_model(
        problem_model.model, target, fmt, check=lambda path: check_target(path, force=force)
    )
    click.echo(f"wrote {', '.join(str(path) for path in written)}", err=True)


@cli.command("table")
@click.argument("run_dirs", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option(
    "--table",
    "which",
    type=click.Choice(["1", "2", "3", "4", "stats", "motion", "global", "robots"]),
    default=None,
    help="Default: 1 and 2; 3 = continuous time; 4 or stats = verdicts over starts (Table 4); "
    "motion = human-likeness of each Pb motion; global = Pa's best objective, bound and gap; "
    "robots = each robot's solver ranking side by side.",
)
@click.option(
    "--format", "fmt", type=click.Choice(["markdown", "csv", "latex"]), default="markdown", show_default=True
)
@click.option(
    "--starts",
    type=click.Choice(["first", "best"]),
    default="first",
    show_default=True,
    help="Start 0 only, or each solver's best verified start.",
)
@record_filters
def table_command(run_dirs, which, fmt, starts, only_problems, only_solvers) -> None:
    """Tables 1–2 of the paper (Table 3: Pb in continuous time; stats: verdict statistics; motion:
    human-likeness; robots: rankings per robot) from the records of one run directory or several."""
    from ..report.tables import render, starts_refusal
    from ..store.reading import read_run_records

    which = "stats" if which == "4" else which  # Table 4 is the verdict statistics, as the docs call it
    refusal = starts_refusal(which, starts)
    if refusal:
        raise UserError(refusal)
    if len({Path(run_dir).resolve() for run_dir in run_dirs}) < len(run_dirs):
        raise UserError("a run directory is given twice: its records would count twice")
    read = [record for run_dir in run_dirs for record in read_run_records(run_dir)]
    records = kept_records(read, only_problems, only_solvers)
    if starts == "best" and max((r.get("start") or 0 for r in records), default=0) == 0:
        shown = ", ".join(str(run_dir) for run_dir in run_dirs)
        click.echo(f"note: {shown} has one start per solve (start 0): --starts best shows start 0", err=True)
    table = int(which) if which in ("1", "2", "3") else which
    click.echo(render(records, table=table, fmt=fmt, starts=starts))


@cli.command("verify")
@click.argument("run_dir", type=click.Path(path_type=Path))
def verify_command(run_dir) -> None:
    """Re-check every record of a run directory with today's code (exit 1 on any disagreement)."""
    from ..judge.verify_run import recheck_run

    count, disagreements = recheck_run(
        run_dir, lambda n: click.echo(f"re-checking {n} records of {run_dir} …", err=True)
    )
    for line in disagreements:
        click.echo(line)
    click.echo(f"{count} records re-checked, {len(disagreements)} disagreements", err=True)
    if disagreements:
        raise SystemExit(1)


_warned: set[str] = set()


def _warn(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings are one line each, once each, without the source location a user has no use for."""
    if str(message) not in _warned:
        _warned.add(str(message))
        click.echo(f"aros-bench: warning: {message}", err=True)


def main(argv: list[str] | None = None) -> int:
    """Entry point: bad input is one line on stderr and exit status 2, never a traceback."""
    previous = {sig: signal.signal(sig, _terminate) for sig in (signal.SIGTERM, signal.SIGHUP)}  # as Ctrl-C
    shown, warnings.showwarning = warnings.showwarning, _warn
    try:
        cli.main(args=argv, prog_name="aros-bench", standalone_mode=False)
    except UserError as exc:
        click.echo(f"aros-bench: error: {exc}", err=True)
        return exc.exit_code
    except click.exceptions.Abort:
        click.echo("aros-bench: interrupted", err=True)
        return 130
    except click.ClickException as exc:  # click lists a choice's values on lines of their own
        click.echo(f"aros-bench: error: {' '.join(exc.format_message().split())}", err=True)
        return 2
    except KeyboardInterrupt:
        click.echo("aros-bench: interrupted", err=True)
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    except OSError as exc:  # the environment, not our code: an unwritable folder, a full disk
        where = f" ({exc.filename})" if exc.filename else ""
        full = exc.errno == errno.ENOSPC
        hint = "; free some space, then continue a sweep with bench --resume" if full else ""
        click.echo(f"aros-bench: error: {exc.strerror or exc}{where}{hint}", err=True)
        return 2
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        warnings.showwarning = shown
    return 0


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def run() -> None:
    code = main()
    # A command that never loaded the preparation bound abandoned nothing (importing it here would
    # load the harness on the way out). An abandoned preparation's thread still runs: the
    # interpreter's exit would wait on it and on freeing what it built (seconds); none of it is kept.
    prep_bound = sys.modules.get("aros_bench.sweep.prep_bound")
    if prep_bound is not None and prep_bound.abandoned:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
