"""The commands that solve: run, bench, reference (regress: cli/regress.py). Each checks its flags, calls the
harness, and prints; none of them knows a solver or a model."""

from __future__ import annotations

import contextlib
import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import click

from ..errors import UserError
from ..sweep.limits import MAX_SOLVES
from .options import listed, parse_angles, path_option, problem_options
from .output import emit_table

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

CONTINUOUS_COLUMNS = [
    "grid",
    "rounds",
    "rows_final",
    "plan_s",
    "judge_s",
    "certified",
    "certified_min_margin",
    "certified_where",
]


def _cell(record: dict, key: str) -> str | None:
    value = record.get(key)
    if value is None:
        return None
    if key == "objective":
        return f"{value:.6f}"
    if key in ("cpu_s", "check_s", "plan_s", "judge_s"):
        return f"{value:.3f}"
    if key == "max_violation":
        return f"{value:.1e}"
    if key == "certified_min_margin":
        return f"{value:.6g}"
    if key == "certified_where":  # the lowest bound's row when certified, the worst value's when not
        if value["object"] in ("joint_low", "joint_high"):
            return f"τ={value['tau']:.4g} joint {value['sphere']} ({value['object']})"
        return f"τ={value['tau']:.4g} sphere {value['sphere']} vs {value['object']}"
    return str(value)


@click.command("run")
@problem_options
@click.option(
    "--solver",
    "solvers",
    multiple=True,
    help="Solver name (repeatable, or comma-separated: ipopt,uno-filtersqp); 'all' = every available.",
)
@click.option("--starts", type=int, default=1, show_default=True, help="Deterministic multi-start count K.")
@click.option(
    "--perturbed",
    type=int,
    default=0,
    show_default=True,
    help="P copies of start 0, each moved by ±1e-7 rad of seeded noise (stability of the verdict).",
)
@click.option("--option", "options", multiple=True, help="SOLVER.KEY=VALUE (repeatable).")
@click.option(
    "--time-limit", "time_limit", type=float, default=60.0, show_default=True, help="Per solve, seconds."
)
@path_option("--out", help="Output directory (default results/runs/<UTC timestamp>).")
@click.option("--json", "as_json", is_flag=True, help="One JSON record per solve on stdout.")
@click.option("-j", "--jobs", type=int, default=1, show_default=True, help="Worker processes at once.")
@click.option(
    "--force",
    is_flag=True,
    help=f"Start --out DIR over when it holds records; run more than {MAX_SOLVES:,} solves.",
)
@click.option(
    "--grid",
    default="fixed",
    show_default=True,
    help="Pb: fixed (rows at the grid's instants) or adaptive (rows wherever needed, certified in "
    "continuous time; --dt is the starting grid, default 0.1).",
)
@click.option(
    "--max-rounds", "max_rounds", type=int, default=30, show_default=True, help="Adaptive round limit."
)
@click.option(
    "--certify", is_flag=True, help="Pb on a fixed grid: also prove (or refute) it in continuous time."
)
@click.option(
    "--all-records",
    "all_records",
    is_flag=True,
    help="With --starts K > 1 or --perturbed P: every record, not the summary per solver.",
)
def run_command(
    problem,
    scene_file,
    part,
    dt,
    theta_f_deg,
    solvers,
    starts,
    perturbed,
    options,
    time_limit,
    out,
    as_json,
    jobs,
    force,
    grid,
    max_rounds,
    certify,
    all_records,
) -> None:
    """Solve one problem with one or more solvers; every answer is checked independently."""
    from ..sweep.request import RunRequest, execute
    from .options import parse_options

    request = RunRequest(
        problem=problem,
        scene_file=scene_file,
        part=part,
        dt=dt,
        solvers=listed(solvers),
        starts=starts,
        perturbed=perturbed,
        options=parse_options(options),
        theta_f_deg=parse_angles(theta_f_deg),
        time_limit_s=time_limit,
        out_dir=out,
        jobs=jobs,
        force=force,
        grid=grid,
        max_rounds=max_rounds,
        certify=certify,
    )
    shown: list[dict] = []

    def emit(record) -> None:
        if as_json:
            click.echo(record.to_json())
        else:
            shown.append(json.loads(record.to_json()))
            copy = f" copy {record.perturbation}" if record.perturbation is not None else ""
            click.echo(
                f"  {record.problem} {record.solver} start {record.start}{copy}: {record.status}", err=True
            )

    if jobs > 1:
        click.echo(f"note: -j {jobs}: solves share the machine, timings are not comparable", err=True)
    out_dir, sweep = execute(request, emit)
    if as_json:
        pass
    elif (starts > 1 or perturbed > 0) and not all_records:
        from ..report.table4 import SUMMARY_COLUMNS, run_summary

        emit_table(run_summary(shown), SUMMARY_COLUMNS)
        click.echo(f"every record: --all-records, or aros-bench table {out_dir} --table stats", err=True)
    else:
        columns = RUN_COLUMNS + ["perturbation"] * (perturbed > 0)
        columns += CONTINUOUS_COLUMNS if any(r.get("certified") is not None for r in shown) else []
        emit_table([{k: _cell(r, k) for k in columns} for r in shown], columns)
    click.echo(f"records: {out_dir}", err=True)
    _end(sweep)


def _end(sweep) -> None:
    """Say why records are absent; exit 1 when nothing at all was solved."""
    for reason, count in sweep.absent.items():
        click.echo(f"{'' if count == 1 else f'{count} × '}{reason}", err=True)
    if sweep.solved_nothing:
        click.echo("nothing was solved", err=True)
        raise SystemExit(1)


@click.command("bench")
@path_option("--config", "config_file", help="Sweep config, e.g. configs/paper.toml.", required=True)
@path_option("--out", help="Output directory (default results/runs/<UTC timestamp>).")
@click.option("-j", "--jobs", type=int, default=None, help="Local worker processes at once [default: 1].")
@click.option("--resume", is_flag=True, help="Continue --out DIR, skipping what it already holds.")
@click.option("--repeats", type=int, default=None, help="Repeats per solve (overrides the config).")
@click.option(
    "--force",
    is_flag=True,
    help=f"Start --out DIR over when it holds records; run more than {MAX_SOLVES:,} solves.",
)
@click.option("--dry-run", is_flag=True, help="Print the plan (solves, time bound) and stop.")
@click.option(
    "--backend",
    type=click.Choice(["local", "dask"]),
    default="local",
    show_default=True,
    help="Where the solves run: forked workers here, or a Dask cluster (docs/distributed.md).",
)
@click.option(
    "--scheduler",
    default=None,
    help="With --backend dask: a running scheduler's ADDRESS (tcp://HOST:PORT), or local:N for a "
    "LocalCluster of N worker processes started here.",
)
def bench_command(config_file, out, jobs, resume, repeats, force, dry_run, backend, scheduler) -> None:
    """Run a sweep: every solve in its own worker process under its time limit."""
    from ..judge.solve import new_run_id
    from ..sweep.config import load_config
    from ..sweep.prep_cost import check_cost
    from ..sweep.request import sweep_out_dir

    _check_backend(backend, scheduler, jobs)
    jobs = jobs or 1
    if repeats is not None and repeats < 1:
        raise UserError(f"--repeats must be at least 1, got {repeats}")
    config = load_config(config_file)
    if dry_run:
        _print_plan(config, repeats, jobs, out)
        return
    config.check_size(repeats, force)
    check_cost(config, force)
    with _backend(backend, scheduler, jobs) as where:  # connected first: --force clears only then
        out = sweep_out_dir(out, resume, force, new_run_id())
        out.mkdir(parents=True, exist_ok=True)
        if where.jobs > 1:
            click.echo(
                f"note: {where.jobs} workers: solves share their machines, timings are not comparable",
                err=True,
            )
        sweep = _sweep(config, out, where, repeats, resume, force)
    summary = (
        ", ".join(f"{status} {n}" for status, n in sorted(sweep.counts.items())) or "nothing left to run"
    )
    click.echo(f"{summary}; records: {out}", err=True)
    _end(sweep)


def _check_backend(backend: str, scheduler: str | None, jobs: int | None) -> None:
    if jobs is not None and jobs < 1:
        raise UserError(f"-j must be at least 1, got {jobs}")
    if scheduler is not None and backend != "dask":
        raise UserError("--scheduler needs --backend dask")
    if backend == "dask" and scheduler is None:
        raise UserError("--backend dask needs --scheduler ADDRESS (a running dask scheduler) or local:N")
    if backend == "dask" and jobs is not None:
        raise UserError("-j is the local backend's pool; with --backend dask the workers are the cluster's")
    if backend == "dask":
        from ..sweep.backends.dask_cluster import parse_scheduler

        parse_scheduler(scheduler or "")


@contextlib.contextmanager
def _backend(backend: str, scheduler: str | None, jobs: int) -> Iterator[Any]:
    if backend == "dask":
        from ..sweep.backends.dask_cluster import dask_backend

        with dask_backend(scheduler or "") as connected:
            yield connected
    else:
        from ..sweep.backends.local import LocalBackend

        yield LocalBackend(jobs)


def _sweep(config, out: Path, backend, repeats: int | None, resume: bool, force: bool):
    from ..sweep.runner import Sweep
    from .progress import progress_bar

    with progress_bar(backend.description) as update:
        sweep = Sweep(config, out, backend.jobs, repeats, resume, update, backend=backend, forced=force)
        sweep.execute()
    return sweep


def _print_plan(config, repeats: int | None, jobs: int, out: Path | None = None) -> None:
    """The sweep's cells, its solve count and a bound on its time (every solve at its limit); and,
    when --out holds a run of the same cells, the time its records took."""
    from ..solvers.base import WALL_MULTIPLE, cpu_kill_s

    cells = config.planned(repeats)
    rows = [
        {"problem": p, "dt": dt, "solver": s, "solves": n, "time_limit_s": limit}
        for p, dt, s, n, limit in cells
    ]
    emit_table(rows, ["problem", "dt", "solver", "solves", "time_limit_s"])
    solves = sum(n for _, _, _, n, _ in cells)
    if solves > MAX_SOLVES:
        click.echo(f"note: more than {MAX_SOLVES:,} solves: bench refuses them without --force", err=True)
    cores = min(jobs, os.cpu_count() or 1)  # limits are CPU seconds: more workers than cores share them
    bound = sum(n * cpu_kill_s(limit) for _, _, _, n, limit in cells) / cores
    click.echo(
        f"{solves:,} solves; at most about {bound / 60:.1f} min at -j {jobs} (every solve stopped at its "
        f"CPU limit plus allowance, on {cores} core{'s' * (cores > 1)}; building the instances and "
        "reference solves not counted, and a solve that waits without CPU is killed only at its "
        f"wall-clock backstop, {WALL_MULTIPLE:g}× its limit)",
        err=True,
    )
    _print_preparation(config)
    past = _past_wall_s(out, cells)
    if past is not None:
        click.echo(f"about {past / cores / 60:.1f} min judging by the records in {out}", err=True)


def _print_preparation(config) -> None:
    """Each instance's estimated preparation, and which ones bench refuses without --force."""
    from ..sweep.prep_cost import config_costs, over_bound

    for shown, cost, limit in config_costs(config):
        refused = over_bound(cost, limit)
        said = f"; {refused}: bench refuses it without --force" if refused else ""
        click.echo(f"preparing {shown}: {cost.words()}{said}", err=True)


def _past_wall_s(out: Path | None, cells) -> float | None:
    """Wall seconds the cells would take at the median wall time their records in `out` took (an
    absent solver's 0 s; cells without records at their CPU limit); None without such records."""
    from statistics import median

    from ..judge.record_view import views
    from ..solvers.base import cpu_kill_s
    from ..store.reading import read_records

    held = views(read_records(out)) if out is not None else []  # [] where --out holds no records
    walls: dict[tuple, list[float]] = {}
    for r in held:
        if r.fixed:  # an absent solver's record has no wall time: 0 s
            wall = float(r.get("wall_s")) if isinstance(r.get("wall_s"), int | float) else 0.0
            walls.setdefault((r.problem, r.get("dt"), r.solver), []).append(wall)
    known = [(n, walls.get((p, dt, s))) for p, dt, s, n, _ in cells]
    if not any(w for _, w in known):
        return None
    limits = [limit for *_, limit in cells]
    return sum(
        n * (median(w) if w else cpu_kill_s(limit)) for (n, w), limit in zip(known, limits, strict=True)
    )


@click.command("reference")
@click.argument("scenes", nargs=-1, required=True, type=click.Path(path_type=Path))
@click.option("--solver", default="ipopt", show_default=True, help="The solver of the reference Pa solve.")
@click.option(
    "--starts", type=click.IntRange(min=1), default=16, show_default=True, help="Its start count K."
)
@click.option(
    "--time-limit", "time_limit", type=float, default=60.0, show_default=True, help="Per solve, CPU seconds."
)
def reference_command(scenes, solver, starts, time_limit) -> None:
    """Solve each scene's Pa (ipopt, 16 starts) and write its θf into the file's [reference]."""
    from ..judge.reference import write_reference
    from ..solvers import registry
    from ..sweep.request import check_time_limit

    registry.get(solver)  # an unknown solver is bad input, before any solve
    check_time_limit(time_limit)
    for scene in scenes:
        click.echo(f"{scene}: {write_reference(scene, solver, starts, time_limit)}", err=True)
