"""`aros-bench verify-point`: a solution found elsewhere (NEOS, another machine, a paper), judged
with the checks of every solve (judge/independent.py) and turned into the record a solve would write.

Two ways in:
- an AMPL .sol answering the .nl that `aros-bench export` wrote; its primal values come in the
  .nl's variable order, which the .col file written beside the .nl names (`theta_f[j]` for Pa,
  `theta_b[j]` for Pb), so they are mapped to joints by name. The .sol's solve_result_num is the
  outside solver's claim (solvers/ampl.py's map), judged by judge/status.py like any other.
- a text file of joint values (rad; mm for a sliding joint): every joint (ARoS 11), or the free
  ones only (ARoS: Pa 7, Pb 10) in joint order; whitespace or commas between values, `#` starts
  a comment. It carries no claim, so its status is `feasible` or `failed`, never `optimal`.

Every problem with the input is a UserError (one line, exit 2): a missing or unreadable file, a
count of values that fits neither form, a value that is not a finite angle, a .sol whose primals
do not match its .col, a .col naming variables of another problem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError
from ..models.feasibility import FEAS_TOL
from ..models.pyomo_model import ProblemModel
from ..nlp.prepared import Prepared, full_x
from ..problem.instance import Instance
from ..solvers.ampl import claim_of, read_sol
from ..solvers.base import Claim
from ..store.records import Record
from .independent import verify_point
from .record_view import instance_label
from .solve import base_record, new_run_id, record_verification

OUTSIDE = "outside"
MAX_ANGLE_RAD = 1e3  # a joint angle beyond this is not an angle in rad (no joint turns 160 times)


@dataclass(frozen=True)
class SolAnswer:
    """A .sol file read and paired with its .col names, not yet mapped to a problem."""

    names: list[str]
    primals: list[float]
    claim: Claim
    solver_status: str
    message: str | None


@dataclass(frozen=True)
class OutsidePoint:
    """Every joint (rad; mm sliding) and what the outside solver said about them (claim None: nothing)."""

    theta: np.ndarray
    claim: Claim | None = None
    solver_status: str | None = None
    message: str | None = None


def solver_label(name: str | None) -> str:
    """`outside`, or `outside:<name>` for --solver-name NAME."""
    if name is None:
        return OUTSIDE
    name = name.strip()
    if not name or not name.isprintable():
        raise UserError(f"--solver-name {name!r}: give a printable, non-empty name")
    return f"{OUTSIDE}:{name}"


def read_text(path: Path, what: str) -> str:
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{what} {path}: no such file") from None
    except IsADirectoryError:
        raise UserError(f"{what} {path} is a directory, not a file") from None
    except UnicodeDecodeError:
        raise UserError(f"{what} {path} is not a text file") from None
    except OSError as error:
        raise UserError(f"{what} {path}: {error.strerror or error}") from None


def checked_angle(value: float, where: str) -> float:
    if not math.isfinite(value) or abs(value) > MAX_ANGLE_RAD:
        raise UserError(
            f"{where}: {value!r} is not a joint angle in rad (finite, |value| ≤ {MAX_ANGLE_RAD:g})"
        )
    return value


def _angle(token: str, where: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise UserError(f"{where}: {token!r} is not a number") from None
    return checked_angle(value, where)


def parse_angles_text(text: str, where: str) -> list[float]:
    """Numbers separated by whitespace or commas; `#` to the end of a line is a comment."""
    values: list[float] = []
    for number, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0]
        values.extend(_angle(token, f"{where}:{number}") for token in body.replace(",", " ").split())
    return values


def read_x_file(path: Path) -> list[float]:
    """--x FILE's numbers (rad), checked as angles; how many are needed is x_point's to say."""
    return parse_angles_text(read_text(path, "--x"), f"--x {path}")


def x_point(values: list[float], instance: Instance, where: str) -> OutsidePoint:
    """Every joint's value (ARoS: 11), or the free ones in joint order (fixed joints at their values)."""
    free = instance.free_joints
    if len(values) == len(instance.start_rad):
        return OutsidePoint(np.array(values, dtype=float))
    if len(values) == len(free):
        return OutsidePoint(full_x(instance, np.array(values, dtype=float)))
    joints = ", ".join(f"θ{j}" for j in free)
    raise UserError(
        f"{where}: expected {len(instance.start_rad)} joint values (rad; mm for a slide) or the "
        f"{len(free)} free ones of {instance.name} "
        f"({joints}), got {len(values)} values"
    )


def default_col(sol_path: Path) -> Path:
    return sol_path.with_suffix(".col")


def read_sol_answer(sol_path: Path, col_path: Path | None) -> SolAnswer:
    """The .sol's primals beside the .col's names (--col, else FILE.col beside the .sol)."""
    if not sol_path.is_file():
        read_text(sol_path, "--sol")  # says why, as one line
        raise UserError(f"--sol {sol_path} is not a regular file")
    given = col_path is not None
    col = col_path if col_path is not None else default_col(sol_path)
    if not col.is_file():
        how = "" if given else f" (none beside {sol_path}; give --col FILE)"
        raise UserError(
            f"--sol needs the .col file that `aros-bench export` wrote beside the .nl: "
            f"{col} is not a file{how}"
        )
    names = read_text(col, "--col").split()
    try:
        sol = read_sol(sol_path)
    except OSError as error:
        raise UserError(f"--sol {sol_path}: {error.strerror or error}") from None
    except ValueError as error:
        raise UserError(f"--sol {sol_path} is not an AMPL .sol file (text format): {error}") from None
    if len(sol.primals) != len(names):
        raise UserError(
            f"--sol {sol_path} holds {len(sol.primals)} primal values but {col} names {len(names)} "
            "variables: not the answer to that .nl"
        )
    number = sol.solve_result_num
    if number is None:
        claim, message = Claim.FAILED, "no solve_result_num in the .sol"
    else:
        claim, message = claim_of(number, sol.message), None
    status = f"{sol.message} (solve_result_num {number})"
    return SolAnswer(names, list(sol.primals), claim, status, message)


def sol_point(answer: SolAnswer, problem: ProblemModel, where: str) -> OutsidePoint:
    """The .col names mapped to joints of this problem's model; joints it does not name (the
    fixed ones, which the .nl writer substitutes) at their fixed values."""
    instance = problem.instance
    joint_of = {var.name: joint for joint, var in problem.variable.items()}
    theta = instance.start_rad.copy()
    seen: set[str] = set()
    for name, value in zip(answer.names, answer.primals, strict=True):
        if name not in joint_of:
            known = ", ".join(problem.variable[j].name for j in instance.free_joints)
            raise UserError(f"{where}: the .col names {name!r}, not a variable of {instance.name} ({known})")
        if name in seen:
            raise UserError(f"{where}: the .col names {name!r} twice")
        seen.add(name)
        theta[joint_of[name] - 1] = checked_angle(float(value), f"{where}: {name}")
    missing = [problem.variable[j].name for j in instance.free_joints if problem.variable[j].name not in seen]
    if missing:
        raise UserError(f"{where}: no value for {', '.join(missing)}: not an answer to {instance.name}")
    return OutsidePoint(theta, answer.claim, answer.solver_status, answer.message)


def judge_outside(prepared: Prepared, point: OutsidePoint, solver: str) -> tuple[Record, bool]:
    """The record a solve ending at this point would have, and whether the point passes: feasible
    and, for Pb, collision-free on the dense check. The x is judged as given (fixed joints too)."""
    instance = prepared.instance
    record = base_record(prepared, solver, new_run_id())
    record.solver_status = point.solver_status
    record.message = point.message
    theta = np.asarray(point.theta, dtype=float)
    check = verify_point(instance, theta)
    record_verification(record, theta, check, point.claim)
    passed = check.feasible and (check.dense is None or check.dense.collision_free)
    return record, passed


def summary(record: Record, passed: bool, sliding: bool = False) -> list[str]:
    """A few lines for a person: what was judged, the verdict, the numbers behind it; `sliding`:
    the robot has a sliding joint, whose value is in mm."""
    dense = record.collision_free is not None
    if passed:
        verdict = "passes: feasible" + (", collision-free on the dense check" if dense else "")
    elif record.collision_free is False and (record.max_violation or 0.0) <= FEAS_TOL:
        verdict = "fails: feasible on its grid, not collision-free between grid points (dense check)"
    else:
        verdict = "fails: not feasible"
    lines = [
        f"{instance_label((record.problem, record.dt, record.grid))} {record.solver}: {record.status} — "
        f"the point {verdict}",
        f"  objective       {record.objective}",
        f"  max_violation   {record.max_violation} (feas_tol {FEAS_TOL:g})",
    ]
    if record.collision_free is not None:
        where = record.dense_where or {}
        lines.append(
            f"  dense check     collision_free {str(record.collision_free).lower()}: least margin "
            f"{record.dense_min_margin:.6g} at τ={where.get('tau', float('nan')):.4g}, "
            f"sphere {where.get('sphere')}, {where.get('object')}; joint excess {record.joint_excess:.3g} rad"
        )
    if record.solver_status:
        lines.append(f"  solver said     {record.solver_status}")
    if record.message:
        lines.append(f"  note            {record.message}")
    unit = "rad; mm for a slide" if sliding else "rad"
    lines.append(f"  x ({unit}) ".ljust(18) + ", ".join(f"{v:.9g}" for v in record.x or []))
    return lines
