"""Command-line options shared by several commands: which problem, angles, and
`--option SOLVER.KEY=VALUE` (split at the first '=', then at the last '.'; the value is a TOML
scalar, and a bare word that is not valid TOML is kept as a string)."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

import click

from ..errors import UserError


def listed(values: tuple[str, ...]) -> list[str]:
    """A list flag's values, repeated or comma-separated alike: ("a,b", "c") → ["a", "b", "c"]."""
    return [item.strip() for value in values for item in value.split(",") if item.strip()]


def record_filters(func):
    """--problem and --solver on commands that read runs: keep only those records (repeatable or
    comma-separated; a Pb problem name keeps all its Δ and grids)."""
    func = click.option(
        "--solver", "only_solvers", multiple=True, help="Only these solvers' records (repeatable, or a,b)."
    )(func)
    return click.option(
        "--problem", "only_problems", multiple=True, help="Only these problems' records (P1a, P2b, …)."
    )(func)


def kept_records(records: list[dict], problems: tuple[str, ...], solvers: tuple[str, ...]) -> list[dict]:
    """The records the filters keep; UserError when they keep none (a misspelt name says so)."""
    wanted_p, wanted_s = set(listed(problems)), set(listed(solvers))
    kept = [
        r
        for r in records
        if (not wanted_p or r.get("problem") in wanted_p) and (not wanted_s or r.get("solver") in wanted_s)
    ]
    if not kept:
        have = (
            sorted({str(r.get("problem")) for r in records}),
            sorted({str(r.get("solver")) for r in records}),
        )
        raise UserError(
            f"--problem/--solver keep no record; the run has problems {', '.join(have[0])} and solvers "
            f"{', '.join(have[1])}"
        )
    return kept


def path_option(*names: str, help: str, required: bool = False, default: Path | None = None):
    """A file or folder flag (a Path; `default`, shown in --help, or None when not given; a required
    one missing is bad input)."""
    if required:  # click 8.5 does not enforce required=True on an option with default=None
        return click.option(*names, type=click.Path(path_type=Path), required=True, help=help)
    kind = click.Path(path_type=Path)
    return click.option(*names, type=kind, default=default, show_default=default is not None, help=help)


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


def parse_value(text: str) -> Any:
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text
    if isinstance(value, dict | list):
        raise UserError(f"option value {text!r} must be a scalar (number, string, true/false)")
    return value


def parse_options(items: tuple[str, ...] | list[str]) -> dict[str, dict[str, Any]]:
    """{'ipopt': {'max_iter': 50}} from ['ipopt.max_iter=50']."""
    parsed: dict[str, dict[str, Any]] = {}
    for item in items:
        target, sep, value = item.partition("=")
        solver, dot, key = target.rpartition(".")
        if not sep or not dot or not solver or not key:
            raise UserError(f"--option {item!r}: expected SOLVER.KEY=VALUE")
        parsed.setdefault(solver, {})[key] = parse_value(value)
    return parsed
