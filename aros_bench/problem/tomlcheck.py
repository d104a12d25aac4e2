"""Typed reading of TOML tables with errors that name the file and the key."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from ..errors import UserError


def load_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file, turning every failure into a one-line UserError."""
    try:
        with open(path, "rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise UserError(f"{path}: is a directory, not a TOML file") from None
    except tomllib.TOMLDecodeError as exc:
        raise UserError(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:  # tomllib recurses once per nesting level
        raise UserError(f"{path}: not a scene or config: nested too deeply to read") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{path}: cannot be read: {exc}") from None


class Table:
    """A TOML table being validated: every key read is remembered, unknown keys are errors."""

    def __init__(self, data: Any, file: Path, where: str = ""):
        if not isinstance(data, dict):
            raise UserError(f"{file}: {where or 'top level'}: expected a table")
        self.data = data
        self.file = file
        self.where = where
        self._seen: set[str] = set()

    def key(self, name: str) -> str:
        return f"{self.where}.{name}" if self.where else name

    def fail(self, name: str, message: str) -> UserError:
        return UserError(f"{self.file}: {self.key(name)}: {message}")

    def has(self, name: str) -> bool:
        return name in self.data

    def _get(self, name: str, default: Any, required: bool) -> Any:
        self._seen.add(name)
        if name not in self.data:
            if required:
                raise self.fail(name, "missing (required)")
            return default
        return self.data[name]

    def string(self, name: str, default: str | None = None, *, choices: tuple[str, ...] = ()) -> str:
        value = self._get(name, default, default is None)
        if not isinstance(value, str):
            raise self.fail(name, f"expected a string, got {value!r}")
        if choices and value not in choices:
            raise self.fail(name, f"must be one of {', '.join(choices)}, got {value!r}")
        return value

    def number(
        self,
        name: str,
        default: float | None = None,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        most: float = math.inf,
    ) -> float:
        value = self._get(name, default, default is None)
        return self._check_number(name, value, positive=positive, nonnegative=nonnegative, most=most)

    def _check_number(
        self,
        name: str,
        value: Any,
        *,
        positive: bool = False,
        nonnegative: bool = False,
        most: float = math.inf,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(name, f"expected a number, got {value!r}")
        if isinstance(value, int) and abs(value) >= 1e308:  # float() of it would overflow
            raise self.fail(name, "must be a finite number, got an integer beyond any float")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(name, f"must be a finite number, got {value!r}")
        if positive and value <= 0:
            raise self.fail(name, f"must be positive, got {value!r}")
        if nonnegative and value < 0:
            raise self.fail(name, f"must not be negative, got {value!r}")
        if abs(value) > most:
            raise self.fail(name, f"must lie within ±{most:g}, got {value!r}")
        return value

    def numbers(
        self,
        name: str,
        length: int,
        default: list[float] | None = None,
        *,
        positive: bool = False,
        most: float = math.inf,
    ) -> tuple[float, ...]:
        value = self._get(name, default, default is None)
        if not isinstance(value, list) or len(value) != length:
            raise self.fail(name, f"expected a list of {length} numbers, got {value!r}")
        return tuple(
            self._check_number(f"{name}[{i}]", v, positive=positive, most=most) for i, v in enumerate(value)
        )

    def vector3(
        self, name: str, default: list[float] | None = None, *, positive: bool = False, most: float = math.inf
    ) -> tuple[float, float, float]:
        """Three numbers: a point, a direction or semi-axes."""
        x, y, z = self.numbers(name, 3, default, positive=positive, most=most)
        return x, y, z

    def number_list(self, name: str, default: list[float] | None = None) -> tuple[float, ...]:
        """A list of any length of finite numbers."""
        value = self._get(name, default, default is None)
        if not isinstance(value, list):
            raise self.fail(name, f"expected a list of numbers, got {value!r}")
        return tuple(self._check_number(f"{name}[{i}]", v) for i, v in enumerate(value))

    def strings(self, name: str, default: list[str] | None = None) -> list[str]:
        value = self._get(name, default, default is None)
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.fail(name, f"expected a list of strings, got {value!r}")
        return list(value)

    def integer(self, name: str, default: int | None = None, *, minimum: int = 0) -> int:
        value = self._get(name, default, default is None)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise self.fail(name, f"expected a whole number ≥ {minimum}, got {value!r}")
        return value

    def boolean(self, name: str, default: bool) -> bool:
        value = self._get(name, default, False)
        if not isinstance(value, bool):
            raise self.fail(name, f"expected true or false, got {value!r}")
        return value

    def table(self, name: str, *, required: bool = True) -> Table:
        value = self._get(name, {} if not required else None, required)
        return Table(value, self.file, self.key(name))

    def tables(self, name: str) -> list[Table]:
        value = self._get(name, [], False)
        if not isinstance(value, list):
            raise self.fail(name, "expected an array of tables ([[...]])")
        return [Table(item, self.file, f"{self.key(name)}[{i}]") for i, item in enumerate(value)]

    def done(self) -> None:
        """Reject keys nobody asked for: a typo must not pass silently."""
        unknown = sorted(set(self.data) - self._seen)
        if unknown:
            raise self.fail(unknown[0], "unknown key")
