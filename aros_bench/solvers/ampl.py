"""Any AMPL-protocol executable fed the reduced problem as an .nl file: plugins `ampl:<exe>` and
`couenne` (= the executable `couenne`).

The executable is looked up on PATH first, then in known package folders (pyomo-ripopt's
`bin/ripopt`); without one the plugin is not available (the harness records not_installed).
It runs as `<exe> problem.nl -AMPL key=value ...` in a fresh temporary directory that holds
problem.nl/.row/.col (written by `CompiledNLP.write_nl`); stdout and stderr go to the run's log.
Any key is an option, handed over on argv as key=str(value) (see the table below); ripopt's
max_wall_time, if given, meets the wall-clock backstop (4 × the run's time limit): the smaller wins.

The run's time limit is CPU seconds of the executable: its RLIMIT_CPU (set between fork and exec)
is the limit plus its allowance (base.cpu_kill_s), and SIGXCPU ends it there: claim time_limit, x =
None. The subprocess timeout is only a wall-clock backstop, base.wall_backstop_s (4 × the limit),
for an executable that neither finishes nor spends CPU; an executable that takes a wall-clock limit
of its own (ripopt's max_wall_time: "ripopt enforces wall-clock only", its max_cpu_time is an alias)
gets the backstop as that limit and GRACE_S seconds more before the timeout, so that it can stop on
its own and write its point. On the timeout it is killed with everything it started: claim
time_limit, x = None. The answer is read from problem.sol (Pyomo's ASL .sol parser; the primal
values come in .nl order, which problem.col names) and mapped back to the NLP's variable order.
A variable the .nl does not contain (it appears in no kept row nor the objective) keeps its start,
clipped into its bounds. The solver status is the .sol's message plus " (solve_result_num N)".
The iteration count is not reported.
"""

from __future__ import annotations

import contextlib
import functools
import importlib.util
import math
import os
import resource
import shutil
import signal
import subprocess
import tempfile
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from ..errors import UserError
from .base import Claim, Limits, Solver, SolveResult, StatusMap, cpu_kill_s, wall_backstop_s
from .describe import module_doc
from .options import OptionSpec, option_error, value_problem

if TYPE_CHECKING:
    from ..nlp.compiled import CompiledNLP

# (python package, folder inside it) where AMPL executables ship
KNOWN_FOLDERS: tuple[tuple[str, str], ...] = (("pyomo_ripopt", "bin"),)
# executables that take a wall-clock limit as an option of their own: they get the backstop
TIME_OPTION = {"ripopt": "max_wall_time"}
GRACE_S = 1.0
VERSION_TIMEOUT_S = 5.0
_versions: dict[str, str | None] = {}
STATUS = StatusMap.table(
    "solve_result_num",
    [
        (range(0, 100), Claim.CONVERGED),
        (range(100, 200), Claim.ACCEPTABLE),
        (range(200, 300), Claim.INFEASIBLE),
        (range(300, 400), Claim.FAILED, "unbounded"),
        (
            range(400, 500),
            Claim.ITERATION_LIMIT,
            'time_limit when the message mentions time (ripopt\'s 401 "Maximum CPU Time Exceeded")',
        ),
    ],
    notes=[
        "no .sol file or no solve_result_num → failed, with the exit code and the last line of output",
        "past its CPU limit (SIGXCPU) or killed by the wall-clock backstop → time_limit, without a point",
    ],
)


@dataclass(frozen=True)
class AnyOptions(OptionSpec):
    """No defaults; any key the executable knows, handed over as key=value on its command line."""

    any_key: ClassVar[bool] = True
    others: str = (
        "on argv as key=str(value); keys with whitespace or '=' are rejected; a value is one scalar, "
        "a number finite (OptionSpec rules 1–2), nothing else is checked"
    )
    owner: str = "the executable"

    def merge(self, solver: str, overrides: dict[str, Any]) -> dict[str, Any]:
        for key, value in overrides.items():
            text = str(key)
            if not text or "=" in text or any(c.isspace() for c in text):
                raise UserError(f"bad option key {solver}.{key!r}: no whitespace or '=' allowed")
            problem = value_problem(value)
            if problem is not None:
                raise option_error(solver, key, value, problem)
        return {**self.defaults, **overrides}


def find_executable(exe: str) -> str | None:
    """The executable's path: PATH first, then the known package folders."""
    found = shutil.which(exe)
    if found:
        return os.path.abspath(found)  # the solver runs in a scratch folder: a relative path would break
    if os.sep in exe:
        return None
    for package, folder in KNOWN_FOLDERS:
        try:
            spec = importlib.util.find_spec(package)  # a top-level package: not imported
        except (ImportError, ValueError):
            continue
        if spec is None or not spec.submodule_search_locations:
            continue
        for location in spec.submodule_search_locations:
            candidate = Path(location) / folder / exe
            if candidate.is_file() and os.access(candidate, os.X_OK):
                return str(candidate)
    return None


@dataclass
class SolFile:
    message: str
    primals: list[float]
    solve_result_num: int | None


def read_sol(path: Path) -> SolFile:
    """An AMPL .sol file in text format (message, the Options block, duals, primals, then
    `objno <i> <solve_result_num>`), read by Pyomo's ASL .sol parser. What that parser refuses but
    executables do write — no Options block (older pounce-solver), an objno line without its code — is
    read leniently (solve_result_num None); ValueError when it is not a .sol at all."""
    from pyomo.contrib.solver.common.util import SolverError
    from pyomo.contrib.solver.solvers.asl_sol_reader import parse_asl_sol_file

    try:
        with open(path, errors="replace") as handle:
            data = parse_asl_sol_file(handle)
    except (SolverError, AssertionError, IndexError, ValueError):
        return _read_sol_leniently(path.read_text(errors="replace").splitlines())
    message = "; ".join(line for line in (data.message or "").splitlines() if line.strip())
    return SolFile(message, list(data.primals or []), data.solve_code)


def _read_sol_leniently(lines: list[str]) -> SolFile:
    try:
        if "Options" in (line.strip() for line in lines):
            end = next(i for i, line in enumerate(lines) if line.strip() == "Options")
            message = [line.strip() for line in lines[:end] if line.strip()]
            count = int(lines[end + 1])
            vbtol = count > 4  # the ASL's extra vbtol value after the counts
            start = end + 2 + (count - 2 if vbtol else count) + (1 if vbtol else 0)
        else:  # no Options block: the message ends at the first blank line
            end = next((i for i, line in enumerate(lines) if not line.strip()), len(lines))
            message, start = [line.strip() for line in lines[:end]], end + 1
        _n_con, n_dual, _n_var, n_primal = (int(lines[start + k]) for k in range(4))
        first = start + 4 + n_dual
        primals = [float(value) for value in lines[first : first + n_primal]]
    except (ValueError, IndexError, StopIteration) as error:
        raise ValueError(f"not an AMPL .sol file ({error})") from None
    if len(primals) != n_primal:
        raise ValueError(f"not an AMPL .sol file: {len(primals)} of {n_primal} primal values")
    code = None
    for line in lines[first + n_primal :]:
        words = line.split()
        if len(words) >= 3 and words[0] == "objno":
            code = int(words[2]) if words[2].lstrip("-").isdigit() else None
            break
    return SolFile("; ".join(m for m in message if m), primals, code)


def claim_of(solve_result_num: int, message: str) -> Claim:
    """STATUS's claim, with its note on 400–499: time_limit when the message mentions time."""
    claim = STATUS.claim(solve_result_num)
    if claim == Claim.ITERATION_LIMIT and "time" in message.lower():
        return Claim.TIME_LIMIT
    return claim


class StagedNL:
    """For solvers that read the reduced problem from a file: problem.nl (with its .row/.col) is
    written once per instance and start (`prepare`, in the sweep's parent before it forks) and
    copied into a scratch folder for each solve, so the writing is not booked as solver time."""

    def prepare(self, nlp: CompiledNLP) -> float:
        return nlp.nl_folder()[1]

    @contextlib.contextmanager
    def staged_nl(self, nlp: CompiledNLP) -> Iterator[Path]:
        """A private folder holding a copy of problem.nl/.row/.col for this nlp."""
        written, _ = nlp.nl_folder()
        with tempfile.TemporaryDirectory(prefix="aros-solve-") as folder:
            for file in written.iterdir():
                shutil.copy(file, folder)
            yield Path(folder)


def to_nlp_order(nlp: CompiledNLP, values: dict[str, float]) -> np.ndarray:
    """Values keyed by Pyomo name → an x in nlp.var_names order; a name missing from `values`
    (not in the .nl) keeps its start, clipped into its bounds."""
    start = np.clip(nlp.x0, nlp.lbx, nlp.ubx)
    return np.array([values.get(name, start[j]) for j, name in enumerate(nlp.var_names)], dtype=float)


def _argument(key: str, value: Any) -> str:
    return f"{key}={value}"


def _last_line(path: Path | None) -> str:
    if path is None or not path.exists():
        return ""
    with open(path, "rb") as log:
        log.seek(max(0, path.stat().st_size - 4096))
        tail = log.read().decode(errors="replace").splitlines()
    return next((line.strip() for line in reversed(tail) if line.strip()), "")


def _ask_version(path: str) -> str | None:
    """The first line `<exe> -v` prints; an executable that does not answer within
    VERSION_TIMEOUT_S is killed with everything it started, and has no version."""
    with tempfile.TemporaryFile() as out:
        try:
            process = subprocess.Popen(
                [path, "-v"], stdin=subprocess.DEVNULL, stdout=out, stderr=subprocess.STDOUT
            )
        except OSError:
            return None
        try:
            process.wait(timeout=VERSION_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            _kill(process)
            return None
        except BaseException:
            _kill(process)
            raise
        out.seek(0)
        lines = [line.strip() for line in out.read().decode(errors="replace").splitlines() if line.strip()]
    return lines[0] if lines else None


def _descendants(pid: int) -> list[int]:
    """Every process below pid (Linux /proc; [] where there is none to read)."""
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        with contextlib.suppress(OSError, ValueError):
            for child in (task / "children").read_text().split():
                found += [int(child), *_descendants(int(child))]
    return found


def _limit_cpu(seconds: float) -> None:
    """In the executable's process, before exec: RLIMIT_CPU at `seconds` (whole seconds, rounded
    up), and SIGXCPU's default action (ending it), whatever the parent did with that signal."""
    _, hard = resource.getrlimit(resource.RLIMIT_CPU)
    soft = math.ceil(seconds) if hard == resource.RLIM_INFINITY else min(math.ceil(seconds), hard)
    resource.setrlimit(resource.RLIMIT_CPU, (soft, hard))
    signal.signal(signal.SIGXCPU, signal.SIG_DFL)


def _kill(process: subprocess.Popen) -> None:
    """The executable and everything it started (it shares the worker's process group, so the
    harness also kills them all if the worker itself is killed)."""
    for pid in [*_descendants(process.pid), process.pid]:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.kill(pid, signal.SIGKILL)
    process.wait()


class AmplSolver(StagedNL, Solver):
    family = "ampl"
    packages = ("pyomo-ripopt",)  # ships the ripopt executable (KNOWN_FOLDERS)
    status_map = STATUS

    def __init__(
        self, executable: str, name: str | None = None, table_order: int | None = None, paper_row: str = "—"
    ):
        self.table_order, self.paper_row = table_order, paper_row
        self.executable = executable
        self.name = name or f"ampl:{executable}"
        self.options = AnyOptions()

    def path(self) -> str | None:
        return find_executable(self.executable)

    def available(self) -> tuple[bool, str]:
        if self.path() is None:
            return False, f"no executable {self.executable!r} on PATH or in known package folders"
        return True, ""

    def version(self) -> str | None:
        path = self.path()
        if path is None:
            return None
        if path not in _versions:
            _versions[path] = _ask_version(path)
        return _versions[path]

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        path = self.path()
        if path is None:
            return SolveResult(None, Claim.FAILED, "not run", message=self.available()[1])
        settings = dict(options)
        timeout = wall_backstop_s(float(limits.time_s))
        time_option = TIME_OPTION.get(Path(path).name)
        if time_option is not None:
            given = settings.get(time_option)
            settings[time_option] = min(float(given), timeout) if given is not None else timeout
            timeout += GRACE_S
        with self.staged_nl(nlp) as work:
            command = [path, "problem.nl", "-AMPL", *(_argument(k, v) for k, v in settings.items())]
            with (
                open(limits.log_path, "ab") if limits.log_path is not None else open(os.devnull, "wb")
            ) as log:
                process = subprocess.Popen(
                    command,
                    cwd=work,
                    stdin=subprocess.DEVNULL,
                    stdout=log,
                    stderr=subprocess.STDOUT,
                    preexec_fn=functools.partial(_limit_cpu, cpu_kill_s(float(limits.time_s))),
                    # no group of its own: it stays in the worker's, so whatever way the worker
                    # ends, the harness kills the executable and anything it started with it
                )
                try:
                    code = process.wait(timeout=timeout)
                except subprocess.TimeoutExpired:
                    _kill(process)
                    return SolveResult(
                        None,
                        Claim.TIME_LIMIT,
                        "killed",
                        message=f"{self.executable} killed by the wall-clock backstop ({timeout:g} s; its "
                        f"CPU limit is {limits.time_s:g} s)",
                    )
                except BaseException:
                    _kill(process)
                    raise
            if code == -signal.SIGXCPU:
                return SolveResult(
                    None,
                    Claim.TIME_LIMIT,
                    "killed by SIGXCPU",
                    message=f"{self.executable} passed its {limits.time_s:g} s CPU limit: RLIMIT_CPU "
                    f"ended it at {cpu_kill_s(float(limits.time_s)):g} s of CPU",
                )
            sol_path = work / "problem.sol"
            if not sol_path.exists():
                return SolveResult(
                    None,
                    Claim.FAILED,
                    f"exit code {code}",
                    message=f"{self.executable} wrote no .sol (exit code {code}): "
                    f"{_last_line(limits.log_path) or 'no output'}",
                )
            try:
                sol = read_sol(sol_path)
            except ValueError as error:
                return SolveResult(
                    None,
                    Claim.FAILED,
                    f"exit code {code}",
                    message=f"unreadable .sol (exit code {code}): {error}",
                )
            columns = (work / "problem.col").read_text().split()
        number = sol.solve_result_num
        status = f"{sol.message} (solve_result_num {number})"
        x = None
        if len(sol.primals) == len(columns) and columns:
            x = to_nlp_order(nlp, dict(zip(columns, sol.primals, strict=True)))
        elif not columns and nlp.n:  # nothing in the .nl: every variable keeps its start
            x = to_nlp_order(nlp, {})
        message = "" if code == 0 else f"exit code {code}"
        if number is None:
            return SolveResult(x, Claim.FAILED, status, message=message or "no solve_result_num in the .sol")
        return SolveResult(x, claim_of(number, sol.message), status, message=message)


def ampl_solver(name: str) -> Solver | None:
    """`ampl:<exe>` → AmplSolver(exe); any other name → None."""
    if not name.startswith("ampl:"):
        return None
    executable = name.removeprefix("ampl:")
    return AmplSolver(executable) if executable else None


def register_all(register: Any) -> None:
    # a row of the paper's tables (where Couenne reported an error on every problem)
    register("couenne", lambda: AmplSolver("couenne", name="couenne", table_order=60, paper_row="Couenne"))


__doc__ = module_doc(__doc__, AmplSolver("<exe>"))
