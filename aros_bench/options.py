"""`--option SOLVER.KEY=VALUE`: split at the first '=', then at the last '.'; the value is a
TOML scalar (a bare word that is not valid TOML is kept as a string)."""

from __future__ import annotations

import tomllib
from typing import Any

from .errors import UserError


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
