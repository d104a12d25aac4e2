"""A sweep under several OpenBLAS kernels, for regress (issue 21).

This process's own kernel runs in-process, as any sweep (each solve in its isolated worker). Another
kernel needs a process started with OPENBLAS_CORETYPE set (OpenBLAS reads it once, when it loads):
`python -m aros_bench bench` in a subprocess, whose solves run in isolated workers in turn. Every
record it writes must name that kernel in `provenance.blas`, or the kernel was not taken.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from ..errors import UserError
from ..store.kernels import (
    CORETYPE_VARIABLE,
    KERNELS,
    native_kernel,
    other_kernel,
    reported_as,
    runnable_kernels,
)
from ..store.reading import read_records
from .config import SweepConfig
from .runner import Sweep

NATIVE, OTHER, ALL = "native", "other", "all"


def resolve_kernels(names: Sequence[str], note: Callable[[str], None]) -> list[str]:
    """Kernel names in order, this process's own first: `native`, `other` (one named kernel this
    CPU runs besides its own; a note when there is none), `all` (every named kernel it runs), or
    OpenBLAS core types by name (UserError when unknown or not runnable here)."""
    own = native_kernel()
    if own is None:
        raise UserError("numpy's BLAS here is not OpenBLAS: regress cannot name or change its kernel")
    chosen: list[str] = []
    for name in names:
        if name == NATIVE:
            found = [own]
        elif name == OTHER:
            other = other_kernel()
            if other is None:
                note(f"no OpenBLAS kernel but {own} runs on this CPU: checked under {own} only")
            found = [other] if other else []
        elif name == ALL:
            found = [own, *runnable_kernels()]
        elif name in KERNELS:
            if name not in runnable_kernels():
                raise UserError(
                    f"--kernels {name}: this CPU cannot run it (it runs {', '.join(runnable_kernels())})"
                )
            found = [name]
        else:
            known = ", ".join((NATIVE, OTHER, ALL, *KERNELS))
            raise UserError(f"--kernels: unknown kernel {name!r}; known: {known}")
        for kernel in found:
            if kernel not in chosen:
                chosen.append(kernel)
    if own in chosen:
        chosen.remove(own)
        chosen.insert(0, own)
    return chosen


def sweep_native(config: SweepConfig, out: Path, perturbed: int, progress, jobs: int = 1) -> list[dict]:
    """The config in this process, with `perturbed` copies of start 0 as well (-j `jobs`: solves are
    single-threaded each, so their results do not depend on it)."""
    config = dataclasses.replace(config, perturbed=max(perturbed, config.perturbed))
    Sweep(config, out, jobs=jobs, repeats=1, resume=False, progress=progress).execute()
    return read_records(out)


PROBE = "from aros_bench.store.kernels import native_kernel; print(native_kernel())"


def probe(kernel: str) -> str:
    """What a process started under `kernel` reports as its kernel: checked before a sweep runs
    there (UserError when OpenBLAS did not take it)."""
    done = subprocess.run(
        [sys.executable, "-c", PROBE],
        env=_environment(kernel),
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
    )
    reported = done.stdout.strip()
    if done.returncode != 0 or reported not in reported_as(kernel):
        seen = reported or (done.stderr.strip().splitlines() or [f"exit {done.returncode}"])[-1]
        raise UserError(f"{CORETYPE_VARIABLE}={kernel} was not taken here (the process reported: {seen})")
    return reported


def sweep_under(kernel: str, reported: str, config_file: Path, out: Path, jobs: int = 1) -> list[dict]:
    """The config's start-0 solves in a new process whose OpenBLAS runs `kernel`, which `probe`
    found reported as `reported`."""
    command = [sys.executable, "-m", "aros_bench", "bench", "--config", str(config_file), "--out", str(out)]
    command += ["-j", str(jobs)]
    done = subprocess.run(
        command, env=_environment(kernel), stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL
    )
    if done.returncode != 0:
        raise UserError(f"the run under {CORETYPE_VARIABLE}={kernel} failed (exit {done.returncode}): {out}")
    records = read_records(out)
    ran = {(r.get("provenance") or {}).get("blas") for r in records}
    if ran != {reported}:
        shown = ", ".join(sorted(str(k) for k in ran))
        raise UserError(f"{CORETYPE_VARIABLE}={kernel}: the solves ran on {shown}, not {reported}")
    return records


def _environment(kernel: str) -> dict[str, str]:
    return {**os.environ, CORETYPE_VARIABLE: kernel}
