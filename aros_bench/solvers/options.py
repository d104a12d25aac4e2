"""A plugin's options, each declared once (`Option`: kind, default, range, what it does), and the
rules every override is judged by before the first solve (`OptionSpec.merge`)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

from ..errors import UserError

Probe = Callable[[str, Any], str | None]
KIND_NAMES: dict[type, str] = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
_probed: dict[tuple[str, str, str, Any], str | None] = {}  # (solver, key, type, value) → complaint
NO_RANGE = (0.0, math.inf)  # rule 4: a declared numeric option is a count, a limit or a tolerance


@dataclass(frozen=True)
class Option:
    """One option a plugin declares: its kind, its default (recorded with every run; None: not
    set unless asked, then `unset` says what holds), its range if a number (`bounds`, else ≥ 0),
    what it does (`doc`) and, where it differs, the solver's own name for it (`native`)."""

    key: str
    kind: type | None = None  # bool, int, float or str; with a default, the default's own type
    default: Any = None
    doc: str = ""
    bounds: tuple[float, float] | None = None
    unset: str = ""
    native: str = ""

    def __post_init__(self) -> None:
        if self.default is not None:
            if self.kind is not None and type(self.default) is not self.kind:
                raise TypeError(f"option {self.key}: default {self.default!r} is not of kind {self.kind}")
            object.__setattr__(self, "kind", type(self.default))

    @property
    def range(self) -> tuple[float, float] | None:
        """The interval a value must lie in (numeric kinds only), rule 4's default or `bounds`."""
        if self.kind not in (int, float):
            return None
        return self.bounds or NO_RANGE


@dataclass(frozen=True)
class OptionSpec:
    """Options a plugin accepts: `defaults` (recorded with every run), further declared keys
    (`extra`, with their kind in `kinds`), and — when the plugin has a `probe` — any other key the
    solver itself accepts. A plugin declares them with `OptionSpec.declare(Option(...), ...)`, which
    fills these fields from its options and keeps them (`table`) for its docstring and
    `list solvers --format markdown`; `refused` holds the keys the plugin sets itself (key → why)
    and `others` says, in words, what any other key does.

    `merge` refuses the first bad override with a UserError of one line that names solver.key, the
    value and the rule broken:
    1. a value is one TOML scalar: true/false, an integer, a float or a string;
    2. a number (an int or a float, not a bool) is finite: no nan, no ±inf;
    3. a declared key takes its kind: its default's, else kinds[key] (int: an integer; float: any
       number; str: a string; bool: true or false);
    4. a declared numeric key is ≥ 0, since every numeric option a built-in plugin declares is a
       count, a limit or a tolerance (checked against each plugin's table). A plugin states an
       exception as bounds[key] = (low, high); the built-in ones: scip.node_limit ≥ −1 (SCIP's −1
       is "no limit") and snopt.scale_option in [0, 2] (SNOPT ignores other values unannounced);
    5. a key in `refused` is refused with its reason; without a probe, a key that is not declared
       is unknown;
    6. with a probe, every override (declared or not) is also shown to the solver:
       probe(key, value) is None when the solver takes it, else the solver's complaint (an unknown
       key's starts with "unknown option"). Rule 4 does not bind undeclared keys (IPOPT's
       obj_scaling_factor may be negative, SCIP's heuristics/*/freq = −1 turns a heuristic off):
       their range is the solver's to judge. A probe runs in the parent before the first solve,
       prints nothing to the terminal (solver_output_to), and is asked once per (solver, key,
       value) in a process. A probe that raises ImportError (the solver is not installed here)
       lets the declared keys through on rules 1–4 and refuses the others as unchecked.
    """

    defaults: dict[str, Any] = field(default_factory=dict)
    extra: frozenset[str] = frozenset()
    kinds: dict[str, type] = field(default_factory=dict)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    probe: Probe | None = field(default=None, compare=False)
    table: tuple[Option, ...] = ()
    refused: Mapping[str, str] = field(default_factory=lambda: MappingProxyType({}))
    others: str = ""
    owner: str = ""  # the solver's name in "<owner>'s own" (what holds for an option left unset)
    any_key: ClassVar[bool] = False  # True: any well-formed key goes to the solver (ampl.AnyOptions)

    @classmethod
    def declare(
        cls,
        *options: Option,
        probe: Probe | None = None,
        refused: Mapping[str, str] | None = None,
        others: str = "",
        owner: str = "",
    ) -> OptionSpec:
        """The spec of these options, each declared once: defaults in the order given."""
        keys = [option.key for option in options]
        if len(set(keys)) != len(keys):
            raise ValueError(f"an option declared twice: {keys}")
        return cls(
            defaults={o.key: o.default for o in options if o.default is not None},
            extra=frozenset(o.key for o in options if o.default is None),
            kinds={o.key: o.kind for o in options if o.default is None and o.kind is not None},
            bounds={o.key: o.bounds for o in options if o.bounds is not None},
            probe=probe,
            table=options,
            refused=MappingProxyType(dict(refused or {})),
            others=others,
            owner=owner,
        )

    def rows(self) -> tuple[Option, ...]:
        """Every declared option, as declared (a spec built from dicts: read back from them)."""
        if self.table:
            return self.table
        keys = [*self.defaults, *sorted(set(self.extra) | set(self.kinds) - set(self.defaults))]
        return tuple(
            Option(key, self.kinds.get(key), self.defaults.get(key), bounds=self.bounds.get(key))
            for key in keys
        )

    def declared(self) -> set[str]:
        return set(self.defaults) | set(self.extra) | set(self.kinds)

    def merge(self, solver: str, overrides: dict[str, Any]) -> dict[str, Any]:
        declared = self.declared()
        for key, value in overrides.items():
            if key not in declared and key not in self.refused and self.probe is None:
                known = ", ".join(sorted(declared)) or "none"
                raise UserError(f"unknown option {solver}.{key}; {solver} accepts: {known}")
            problem = value_problem(value)
            if problem is None and key in declared:
                problem = self._declared_problem(key, value)
            if problem is None and key in self.refused:
                problem = self.refused[key]
            if problem is None:
                problem = self._probed(solver, key, value, key in declared)
            if problem is not None:
                raise option_error(solver, key, value, problem)
        return {**self.defaults, **overrides}

    def _declared_problem(self, key: str, value: Any) -> str | None:
        kind = type(self.defaults[key]) if key in self.defaults else self.kinds.get(key)
        if kind is not None and not fits(kind, value):
            return f"takes {KIND_NAMES.get(kind, kind.__name__)}"
        if is_number(value):
            low, high = self.bounds.get(key, NO_RANGE)
            if not low <= value <= high:
                if key not in self.bounds:
                    return "must be >= 0 (a count, a limit or a tolerance)"
                return f"must be >= {low:g}" if high == math.inf else f"must be in [{low:g}, {high:g}]"
        return None

    def _probed(self, solver: str, key: str, value: Any, declared: bool) -> str | None:
        if self.probe is None:
            return None
        token = (solver, key, type(value).__name__, value)
        if token not in _probed:
            try:
                _probed[token] = self.probe(key, value)
            except ImportError as error:  # the solver is not installed here: nothing to ask
                return None if declared else f"cannot be checked, {solver} is not usable here ({error})"
            except Exception as error:  # a probe's own failure is still one line, not a traceback
                return f"{solver} could not check it ({type(error).__name__}: {error})"
        return _probed[token]


def is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def fits(kind: type, value: Any) -> bool:
    """Whether a value is of a kind: an int is no bool; a float kind takes any number."""
    if kind is bool or isinstance(value, bool):
        return kind is bool and isinstance(value, bool)
    if kind is float:
        return is_number(value)
    return isinstance(value, kind)


def value_problem(value: Any) -> str | None:
    """Rules 1 and 2 of OptionSpec, for any option of any plugin (AnyOptions too)."""
    if not isinstance(value, bool | int | float | str):
        return "must be one value: true/false, a number or a string"
    if isinstance(value, float) and not math.isfinite(value):
        return "must be a finite number"
    return None


def option_error(solver: str, key: str, value: Any, problem: str) -> UserError:
    """The one line for a refused option: solver.key, the value, what is wrong (squeezed to a line)."""
    shown = (
        repr(value) if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else value
    )
    text = " ".join(problem.split())
    return UserError(f"option {solver}.{key} = {shown}: {text[:400]}")
