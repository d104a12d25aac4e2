"""The one way the tests drive the command line, and the one check of its answer to bad input.

`aros(*args)` runs `aros-bench ARGS` in this process, through aros_bench.cli.app.main (the entry
point's own error handling: a UserError or a click error is one line and exit status 2), and gives
back its exit status, stdout and stderr. It is the default: it pays no interpreter start-up (seconds
on a loaded machine), and what a command prepares stays prepared for the next one
(nlp/prepared.prepared_for), as it would in one long session.

`aros(*args, process=True)` runs `python -m aros_bench ARGS` in a fresh interpreter instead, and
`start(*args)` starts one in the background. Only for a test that needs a real process:
  - it signals the command while it runs and looks at what is left (sweep/test_worker,
    sweep/test_determinism_and_interrupts, sweep/test_preparation_bound's SIGTERM, the Ctrl-C
    tests of sweep/test_dask_backend);
  - the command must run while the test does something else: kill a Dask worker or the scheduler
    under it (sweep/test_dask_backend);
  - the command needs an environment, or leaves state, the test process must not take on: a fake
    compiler whose engine would stay loaded (nlp/test_compile_notice);
  - it is about the real interpreter: `python -m aros_bench` exits with main's status
    (problem/test_scene). Two more tests start interpreters of their own, not through this driver,
    because what they look at is the interpreter itself: what a fresh one imports
    (package/test_startup_imports) and `python -m` reaching every command (package/test_docs).
"""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

from .interruptible import WAIT_S, sigint_default
from .paths import REPO

ERROR = "aros-bench: error: "


@dataclass(frozen=True)
class Ran:
    """A command's exit status and what it wrote."""

    code: int
    out: str
    err: str

    @property
    def output(self) -> str:
        """stdout then stderr, for a test that looks for words wherever the command put them."""
        return self.out + self.err


def command_line(*args: object) -> list[str]:
    """`python -m aros_bench ARGS` as an argument vector."""
    return [sys.executable, "-m", "aros_bench", *(str(a) for a in args)]


def aros(
    *args: object,
    process: bool = False,
    env: dict[str, str] | None = None,
    cwd: Path | None = None,
    timeout: float = WAIT_S,
) -> Ran:
    """`aros-bench ARGS`: in this process, or with `process=True` in a fresh interpreter (run in
    `cwd`, the repository by default, with `env` added to this process's environment)."""
    argv = [str(a) for a in args]
    if process:
        done = subprocess.run(
            command_line(*argv),
            capture_output=True,
            text=True,
            timeout=timeout,
            cwd=REPO if cwd is None else cwd,
            env={**os.environ, **(env or {})},
        )
        return Ran(done.returncode, done.stdout, done.stderr)
    if env is not None or cwd is not None:
        raise TypeError("in this process, set the environment and the folder with monkeypatch")
    from aros_bench.cli.app import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return Ran(code, out.getvalue(), err.getvalue())


def start(*args: object, env: dict[str, str] | None = None, **popen) -> subprocess.Popen:
    """`python -m aros_bench ARGS` running in the background, SIGINT delivered as a terminal would
    (interruptible.sigint_default), its stdout and stderr pipes of text unless `popen` says otherwise."""
    popen.setdefault("stdout", subprocess.PIPE)
    popen.setdefault("stderr", subprocess.PIPE)
    return subprocess.Popen(
        command_line(*args),
        text=True,
        env={**os.environ, **(env or {})},
        preexec_fn=sigint_default,
        **popen,
    )


def assert_one_line_exit_2(ran: Ran, *words: str) -> str:
    """Bad input as the command line answers it: exit status 2, stderr one line that begins
    "aros-bench: error: " and ends the output, no traceback, and every one of `words` in that line.
    The line, for a test that checks more."""
    assert ran.code == 2, f"exit status {ran.code}, stderr: {ran.err!r}"
    assert ran.err.count("\n") == 1 and ran.err.endswith("\n"), f"not one line: {ran.err!r}"
    assert "Traceback" not in ran.err, ran.err
    assert ran.err.startswith(ERROR), ran.err
    for word in words:
        assert word in ran.err, f"{word!r} not in {ran.err!r}"
    return ran.err.rstrip("\n")
