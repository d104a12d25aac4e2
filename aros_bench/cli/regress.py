"""`aros-bench regress`: re-run a config under one or more OpenBLAS kernels and compare it with the
baseline, or (--update) rewrite the baseline pinning only the rows shown stable (docs/harness.md)."""

from __future__ import annotations

from pathlib import Path

import click

from .options import listed, path_option

UPDATE_PERTURBED = 4  # regress --update: perturbed copies of start 0 a pinned row agrees with


@click.command("regress")
@path_option("--baseline", "baseline_file", default=Path("results/baseline.csv"), help="The pinned rows.")
@path_option("--config", "config_file", default=Path("configs/ci.toml"), help="The sweep to re-run.")
@path_option("--out", help="Where the re-run's records go (default results/runs/<UTC timestamp>).")
@click.option(
    "--update",
    is_flag=True,
    help="Rewrite the baseline from this run, on purpose: rows pinned only where shown stable.",
)
@click.option(
    "--kernels",
    "kernel_names",
    multiple=True,
    help="OpenBLAS kernels to run under (comma-separated or repeated): native (this machine's), other "
    "(one more this CPU runs), all, or Haswell, Zen, Prescott, SkylakeX. Default: native; with "
    "--update, all.",
)
@click.option(
    "--perturbed",
    type=click.IntRange(min=1),
    default=UPDATE_PERTURBED,
    show_default=True,
    help="With --update: perturbed copies of start 0 that a pinned row must agree with.",
)
@click.option(
    "-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True, help="Worker processes at once."
)
def regress_command(baseline_file, config_file, out, update, kernel_names, perturbed, jobs) -> None:
    """Re-run a config and compare objectives, statuses and M with the baseline (exit 1 on a regression)."""
    from ..judge.solve import new_run_id
    from ..report.pinning import pinned_baseline
    from ..report.regress import baseline_rows, compare, failure_table, read_baseline, write_baseline
    from ..sweep.config import load_config
    from ..sweep.kernel_sweeps import ALL, NATIVE, probe, resolve_kernels, sweep_native, sweep_under
    from ..sweep.request import sweep_out_dir
    from .progress import progress_bar

    config = load_config(config_file)
    names = listed(kernel_names)
    kernels = resolve_kernels(
        names or [ALL if update else NATIVE], lambda text: click.echo(f"note: {text}", err=True)
    )
    baseline = None if update else read_baseline(baseline_file)
    reported = {kernel: probe(kernel) for kernel in kernels[1:]}  # before any solve: fails at once
    out = sweep_out_dir(out, False, False, new_run_id(), can_resume=False, can_force=False)
    out.mkdir(parents=True, exist_ok=True)
    records = {}
    with progress_bar() as show:
        records[kernels[0]] = sweep_native(config, out, perturbed if update else 0, show, jobs)
    for kernel in kernels[1:]:
        click.echo(
            f"regress: {config.file} again under OPENBLAS_CORETYPE={kernel} ({out / kernel})", err=True
        )
        records[kernel] = sweep_under(
            kernel, reported[kernel], config.file or config_file, out / kernel, jobs
        )
    if update:
        frame = pinned_baseline(kernels[0], records)
        write_baseline(frame, baseline_file)
        pinned = int(frame["pinned"].sum())
        click.echo(
            f"baseline {baseline_file} rewritten: {len(frame)} rows from {out}, {pinned} pinned "
            f"(stable under {', '.join(kernels)} and {perturbed} perturbed copies), {len(frame) - pinned} "
            "by status class only",
            err=True,
        )
        return
    failures, compared = [], 0
    for kernel, kept in records.items():
        result = compare(baseline, baseline_rows(kept), kernel if len(records) > 1 else None)
        for line in result.warnings:
            click.echo(f"warning: {line}", err=True)
        for line in result.improvements:
            click.echo(f"improvement: {line}")
        failures += result.failures
        compared += result.compared
        if len(records) > 1:
            matched = result.compared - len(result.failures)
            click.echo(f"{kernel}: {matched} of {result.compared} rows match", err=True)
    if failures:
        click.echo(failure_table(failures))
        click.echo(f"{len(failures)} of {compared} rows regressed; records: {out}", err=True)
        raise SystemExit(1)
    click.echo(f"{compared} rows match the baseline under {', '.join(records)}; records: {out}", err=True)
