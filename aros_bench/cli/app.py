"""The aros-bench command line: parse, call one function per command, print."""

from __future__ import annotations

import json
import signal
import sys
from pathlib import Path

import click

from ..errors import UserError
from .options import parse_angles, problem_options
from .report import plot_command, report_command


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


cli.add_command(plot_command)
cli.add_command(report_command)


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
@click.argument("what", type=click.Choice(["problems", "solvers"]))
@click.option("--json", "as_json", is_flag=True, help="JSON lines on stdout.")
def list_command(what: str, as_json: bool) -> None:
    """List the problem instances (with n_vars and M) or the solvers."""
    if what == "problems":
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
    if as_json:
        emit_json(rows)
    else:
        emit_table(rows, columns)


@cli.command("export")
@problem_options
@click.option("--format", "fmt", type=click.Choice(["nl", "gms"]), required=True)
@click.option("--out", type=click.Path(path_type=Path), default=None, help="Output file.")
def export_command(problem, scene_file, part, dt, theta_f_deg, fmt, out) -> None:
    """Write the full model as AMPL .nl (with .row/.col) or GAMS .gms, for NEOS as the paper did."""
    from ..models.catalog import resolve_instance, resolve_scene
    from ..models.export import default_export_name, write_model
    from ..models.pyomo_model import build_model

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
    from ..harness.run import RunRequest, execute
    from .options import parse_options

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


@cli.command("bench")
@click.option(
    "--config",
    "config_file",
    type=click.Path(path_type=Path),
    required=True,
    help="Sweep config, e.g. configs/paper.toml.",
)
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    default=None,
    help="Output directory (default results/runs/<UTC timestamp>).",
)
@click.option("-j", "--jobs", type=int, default=1, show_default=True, help="Worker processes at once.")
@click.option("--resume", is_flag=True, help="Continue --out DIR, skipping what it already holds.")
@click.option("--repeats", type=int, default=None, help="Repeats per solve (overrides the config).")
def bench_command(config_file, out, jobs, resume, repeats) -> None:
    """Run a sweep: every solve in its own worker process under its time limit."""
    from ..harness.config import load_config
    from ..harness.run import default_out_dir
    from ..harness.solve import new_run_id
    from ..harness.sweep import Sweep
    from .progress import progress_bar

    if jobs < 1:
        raise UserError(f"-j must be at least 1, got {jobs}")
    if repeats is not None and repeats < 1:
        raise UserError(f"--repeats must be at least 1, got {repeats}")
    if resume and out is None:
        raise UserError("--resume needs --out DIR (the run to continue)")
    if resume and not out.is_dir():
        raise UserError(f"--resume: no run directory {out}")
    config = load_config(config_file)
    out = out or default_out_dir(new_run_id())
    out.mkdir(parents=True, exist_ok=True)
    if jobs > 1:
        click.echo(f"note: -j {jobs}: solves share the machine, timings are not comparable", err=True)
    with progress_bar() as update:
        counts = Sweep(config, out, jobs, repeats, resume, update).run()
    summary = ", ".join(f"{status} {n}" for status, n in sorted(counts.items())) or "nothing left to run"
    click.echo(f"{summary}; records: {out}", err=True)


@cli.command("table")
@click.argument("run_dir", type=click.Path(path_type=Path))
@click.option("--table", "which", type=click.Choice(["1", "2"]), default=None, help="Default: both.")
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
def table_command(run_dir, which, fmt, starts) -> None:
    """Tables 1–2 of the paper from a run directory's records."""
    from ..report.tables import render
    from ..store.records import read_run_records

    records = read_run_records(run_dir)
    click.echo(render(records, table=None if which is None else int(which), fmt=fmt, starts=starts))


@cli.command("regress")
@click.option(
    "--baseline",
    "baseline_file",
    type=click.Path(path_type=Path),
    default=Path("results/baseline.csv"),
    show_default=True,
)
@click.option(
    "--config",
    "config_file",
    type=click.Path(path_type=Path),
    default=Path("configs/ci.toml"),
    show_default=True,
)
@click.option(
    "--out",
    type=click.Path(path_type=Path),
    default=None,
    help="Where the re-run's records go (default results/runs/<UTC timestamp>).",
)
@click.option("--update", is_flag=True, help="Rewrite the baseline from this run, on purpose.")
def regress_command(baseline_file, config_file, out, update) -> None:
    """Re-run a config and compare objectives, statuses and M with the baseline (exit 1 on a regression)."""
    from ..harness.config import load_config
    from ..harness.run import default_out_dir
    from ..harness.solve import new_run_id
    from ..harness.sweep import Sweep
    from ..report.regress import baseline_rows, compare, failure_table, read_baseline, write_baseline
    from ..store.records import read_records

    config = load_config(config_file)
    baseline = None if update else read_baseline(baseline_file)
    out = out or default_out_dir(new_run_id())
    out.mkdir(parents=True, exist_ok=True)
    Sweep(config, out, jobs=1, repeats=1, resume=False).run()
    current = baseline_rows(read_records(out))
    if update:
        write_baseline(current, baseline_file)
        click.echo(f"baseline {baseline_file} rewritten: {len(current)} rows from {out}", err=True)
        return
    result = compare(baseline, current)
    for line in result.warnings:
        click.echo(f"warning: {line}", err=True)
    for line in result.improvements:
        click.echo(f"improvement: {line}")
    if result.failures:
        click.echo(failure_table(result.failures))
        click.echo(f"{len(result.failures)} of {result.compared} rows regressed; records: {out}", err=True)
        raise SystemExit(1)
    click.echo(f"{result.compared} rows match the baseline; records: {out}", err=True)


@cli.command("verify")
@click.argument("run_dir", type=click.Path(path_type=Path))
def verify_command(run_dir) -> None:
    """Re-check every record of a run directory with today's code (exit 1 on any disagreement)."""
    from ..harness.recheck import recheck_run

    count, disagreements = recheck_run(run_dir)
    for line in disagreements:
        click.echo(line)
    click.echo(f"{count} records re-checked, {len(disagreements)} disagreements", err=True)
    if disagreements:
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> int:
    """Entry point: bad input is one line on stderr and exit status 2, never a traceback."""
    previous = signal.signal(signal.SIGTERM, _terminate)  # stop workers as Ctrl-C does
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
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else 1
    except OSError as exc:  # the environment, not our code: an unwritable folder, a full disk
        where = f" ({exc.filename})" if exc.filename else ""
        click.echo(f"aros-bench: error: {exc.strerror or exc}{where}", err=True)
        return 2
    finally:
        signal.signal(signal.SIGTERM, previous)
    return 0


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt


def run() -> None:
    sys.exit(main())
