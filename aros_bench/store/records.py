"""One record per solve: the docs/harness.md keys, provenance, and atomic JSON-lines / CSV files."""

from __future__ import annotations

import json
import math
import platform
import socket
import subprocess
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from enum import StrEnum
from functools import cache
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as dist_version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .files import append_line_atomic, write_bytes_atomic, write_text_atomic
from .kernels import native_kernel

if TYPE_CHECKING:  # pandas loads when a table of records is written, not for every reader
    import pandas as pd

RECORDS_JSONL = "records.jsonl"
RECORDS_CSV = "records.csv"
SCHEMA_VERSION = 9  # bumped when record keys change (1: the first build; 2: + schema_version;
# 3: + check_s, eval_s, solver_s, engine; 4: + grid, certified, certified_min_margin, rounds,
# working_set, instants, rows_final; 5: + perturbation, straightness, speed_peak_tau, speed_skew,
# jerk_cost, joint_excursion_rad, time_limit_s; 6: + certified_where; 7: + plan_s, judge_s;
# 8: + form, bound_contradicted, bound_trace; 9: + robot, robot_sha256)
GRIDS = ("fixed", "adaptive")
FORMS = ("trig", "poly")  # the algebraic forms a solver may be handed (docs/global.md)
HARNESS_PACKAGES = ("aros-bench", "pyomo", "casadi", "numpy", "scipy")  # what every solve runs on
# The order records have always listed their packages in, so that a record's bytes stay the same.
# It orders, it does not choose: the solvers' packages a record lists are those their plugins
# declare (Solver.packages, read through the registry), and one it does not name comes after these.
RECORDED_ORDER = (*HARNESS_PACKAGES, "nlopt", "unopy", "pyscipopt", "drake", "cyipopt", "pyomo-ripopt")
_solver_packages: Callable[[], Iterable[str]] = tuple


def packages_from(source: Callable[[], Iterable[str]]) -> None:
    """Where provenance finds the solvers' packages: judge/solve.py, which builds every record and
    may import both rooms, points it at solvers/registry.packages (store may not import solvers)."""
    global _solver_packages
    _solver_packages = source


def recorded_packages(solver_packages: Iterable[str]) -> tuple[str, ...]:
    """The harness's packages and the solvers', each once, in RECORDED_ORDER, then any other in the
    order given."""
    chosen = dict.fromkeys((*HARNESS_PACKAGES, *solver_packages))
    place = {name: i for i, name in enumerate(RECORDED_ORDER)}
    return tuple(sorted(chosen, key=lambda name: place.get(name, len(place))))


class Status(StrEnum):
    """A record's status; the order here is the order of precedence (first match wins,
    judge/status.py)."""

    NOT_INSTALLED = "not_installed"
    SKIPPED = "skipped"
    ERROR = "error"
    TIME_LIMIT = "time_limit"
    LOCAL_INFEASIBILITY = "local_infeasibility"
    OPTIMAL = "optimal"
    INFEASIBLE_POINT = "infeasible_point"
    FEASIBLE = "feasible"
    ITERATION_LIMIT = "iteration_limit"
    FAILED = "failed"


class StatusClass(StrEnum):
    """Classes, best first."""

    SOLVED = "solved"
    FEASIBLE = "feasible"
    FAILED = "failed"
    ABSENT = "absent"


CLASS_OF: dict[str, StatusClass] = {
    Status.OPTIMAL: StatusClass.SOLVED,
    Status.FEASIBLE: StatusClass.FEASIBLE,
    **dict.fromkeys(
        (
            Status.TIME_LIMIT,
            Status.LOCAL_INFEASIBILITY,
            Status.INFEASIBLE_POINT,
            Status.ITERATION_LIMIT,
            Status.FAILED,
            Status.ERROR,
        ),
        StatusClass.FAILED,
    ),
    Status.NOT_INSTALLED: StatusClass.ABSENT,
    Status.SKIPPED: StatusClass.ABSENT,
}
CLASS_RANK = {c: rank for rank, c in enumerate(StatusClass)}  # best first


def resume_key(
    *,
    scene_sha256: str,
    part: str,
    n_steps: int | None,
    grid: str,
    solver: str,
    options: dict,
    start: int,
    perturbation: int | None,
    repeat: int,
) -> tuple:
    """What makes two solves the same solve: `bench --resume` skips one that is done (HARNESS.md:
    scene_sha256, part, N_T, grid, solver, options, start, perturbation, repeat)."""
    options_text = json.dumps(options, sort_keys=True)
    return (scene_sha256, part, n_steps, grid, solver, options_text, start, perturbation, repeat)


OPTIONS_FIELD = 5  # where resume_key keeps the options (a held record's: judge/record_view.py record_key)


@dataclass
class Record:
    run_id: str
    timestamp: str
    problem: str
    scene: str
    scene_file: str
    scene_sha256: str
    part: str
    dt: float | None
    N_T: int | None
    n_vars: int
    M: int
    rows_to_solver: int
    solver: str
    solver_version: str | None
    options: dict
    repeat: int
    status: str
    solver_status: str | None
    message: str | None
    objective: float | None
    cpu_s: float | None
    wall_s: float | None
    build_s: float | None
    iterations: int | None
    evaluations: dict | None
    max_violation: float | None
    feas_tol: float
    dense_min_margin: float | None
    dense_where: dict | None
    joint_excess: float | None
    collision_free: bool | None
    primal_bound: float | None
    dual_bound: float | None
    gap: float | None
    x: list[float] | None
    theta_f: list[float] | None
    start: int
    start_x: list[float] | None
    jobs: int
    provenance: dict = field(default_factory=dict)
    schema_version: int = SCHEMA_VERSION  # a record without it is of version 1
    check_s: float | None = None  # CPU of our verification (dense check included; adaptive: + the loop's)
    plan_s: float | None = None  # CPU a planner pays: cpu_s + the adaptive method's own scans
    judge_s: float | None = None  # CPU of the independent judgement alone (re-check, dense, certificate, …)
    eval_s: float | None = None  # CPU inside our callbacks, or the solver's evaluation statistic
    solver_s: float | None = None  # cpu_s − eval_s
    engine: str | None = None  # "c" | "sx": what evaluated the solver's functions (null: a .nl)
    grid: str = "fixed"  # "fixed" | "adaptive" (dt, N_T: the starting grid's)
    certified: bool | None = None  # every Pb row proven to hold on [0, 1] (null: not asked)
    certified_min_margin: float | None = None  # the certificate's bound (or the worst value found)
    certified_where: dict | None = None  # {tau, sphere, object} of that bound's row (or of the worst)
    rounds: int | None = None  # adaptive: solves of the working-set loop
    working_set: list | None = None  # adaptive: [[τ, sphere, object], …] of the final round
    instants: list[float] | None = None  # adaptive: every τ at which rows were imposed
    rows_final: int | None = None  # adaptive: rows the solver saw in the final round
    time_limit_s: float | None = None  # the limit this solve ran under (s): profiles charge failures at it
    perturbation: int | None = None  # 1 … P: a perturbed copy of start 0 (null: an unperturbed start)
    straightness: float | None = None  # Pb: hand-path length / straight-line distance (docs/motion.md)
    speed_peak_tau: float | None = None  # Pb: τ of the hand-speed peak (fraction of T)
    speed_skew: float | None = None  # Pb: skewness of the hand-speed profile over τ
    jerk_cost: float | None = None  # Pb: ∫ ‖d³H/dt³‖² dt of the hand path (mm²/s⁵, T = 1 s)
    joint_excursion_rad: list[float] | None = None  # Pb: max − min of each joint on [0, 1] (rad, mm)
    form: str = "trig"  # "trig" | "poly": the algebraic form the solver was handed (docs/global.md)
    bound_contradicted: bool | None = None  # true: dual_bound above a verified objective of the run
    bound_trace: list | None = None  # [[s, primal, dual], …] of a global solver's progress (thinned)
    robot: str | None = None  # the robot file's `name` (null: a record before schema 9, ARoS's)
    robot_sha256: str | None = None  # the SHA-256 of the robot file's bytes

    def to_json(self) -> str:
        return json.dumps(clean(asdict(self)), allow_nan=False, sort_keys=False)


RECORD_KEYS = tuple(Record.__dataclass_fields__)


def clean(value: Any) -> Any:
    """JSON-ready: numpy to Python, NaN and ±inf to null (never NaN in a record)."""
    if isinstance(value, dict):
        return {k: clean(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [clean(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    return number_or_none(value) if isinstance(value, float) else value


def number_or_none(value: Any) -> float | None:
    """A finite float, or None for anything else (None, NaN, ±inf, a bool, a string, …)."""
    if isinstance(value, bool) or value is None:
        return None
    try:
        value = float(value)
    except (TypeError, ValueError, OverflowError):
        return None
    return value if math.isfinite(value) else None


def provenance(solver_packages: Iterable[str] | None = None) -> dict:
    """Where a solve ran and on what: the host, the machine, the packages (the harness's and the
    solvers': `solver_packages`, else those the judge pointed provenance at) and the commit."""
    found = _solver_packages() if solver_packages is None else solver_packages
    return _provenance(recorded_packages(found))


@cache
def _provenance(names: tuple[str, ...]) -> dict:
    packages: dict[str, str | None] = {}
    for name in names:
        try:
            packages[name] = dist_version(name)
        except PackageNotFoundError:
            packages[name] = None
    return {
        "host": socket.gethostname(),  # where the solve ran (a Dask worker's host on a cluster)
        "platform": platform.platform(),
        "cpu": _cpu_name(),
        "blas": native_kernel(),  # the OpenBLAS kernel (store/kernels.py): results may depend on it
        "python": platform.python_version(),
        "packages": packages,
        "git_commit": _git_commit(),
    }


def _cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5, cwd=Path(__file__).parent
        )
        return out.stdout.strip() or None if out.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return None


def append_record(out_dir: Path, record: Record) -> None:
    """Append one JSON line (atomically). records.csv is regenerated from all lines once, when the
    sweep ends (`write_csv`), not after every record."""
    out_dir.mkdir(parents=True, exist_ok=True)
    append_line_atomic(out_dir / RECORDS_JSONL, record.to_json())


AROS_JOINTS = 11  # every record without `robot` (before schema 9) is ARoS's


def joint_count(record: dict) -> int | None:
    """How many joint values the record's postures hold: ARoS's 11 for a record before schema 9,
    else as its start point or θf lists them (None: neither is there)."""
    if record.get("robot") is None:
        return AROS_JOINTS
    for key in ("start_x", "theta_f"):
        if isinstance(record.get(key), list):
            return len(record[key])
    return None


def _flat(record: dict) -> dict:
    row = {}
    for key, value in record.items():
        if key in ("x", "theta_f") and isinstance(value, list):
            row.update({f"{key}{i + 1}": v for i, v in enumerate(value)})
        elif key in ("x", "theta_f"):
            row.update({f"{key}{i + 1}": None for i in range(joint_count(record) or 11)})
        elif isinstance(value, dict | list):
            row[key] = json.dumps(value)
        else:
            row[key] = value
    return row


def _json_lines(out_dir: Path) -> list[dict]:
    """The whole JSON objects of records.jsonl, unchecked (store/reading.py checks them)."""
    path = out_dir / RECORDS_JSONL
    found = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines() if path.is_file() else []:
        try:
            value = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(value, dict):
            found.append(value)
    return found


def records_frame(out_dir: Path) -> pd.DataFrame:
    """Every whole line of a run's records.jsonl as one flat row: x and theta_f as x1…x11 and
    theta_f1…theta_f11, dicts and lists as JSON text (the columns of records.csv)."""
    import pandas as pd

    return pd.DataFrame([_flat(r) for r in _json_lines(out_dir)])


def write_csv(out_dir: Path, target: Path | None = None) -> Path:
    """records.csv (or `target`) from every line, atomically; a sweep writes it once, at its end."""
    target = target or out_dir / RECORDS_CSV
    write_text_atomic(target, records_frame(out_dir).to_csv(index=False))
    return target


def write_parquet(out_dir: Path, target: Path) -> Path:
    """The same rows as records.csv in a Parquet file (pyarrow), atomically."""
    import io

    buffer = io.BytesIO()
    records_frame(out_dir).to_parquet(buffer, index=False, engine="pyarrow")
    write_bytes_atomic(target, buffer.getvalue())
    return target
