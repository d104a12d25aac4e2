"""Command-line options shared by several commands: which problem, and angles."""

from __future__ import annotations

from pathlib import Path

import click

from .errors import UserError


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
