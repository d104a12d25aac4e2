"""The solver registry: built-in plugins, plugins from the entry-point group
`aros_bench.solvers`, and any that tests register directly; and the facts the rest of the harness
reads from the plugins through it (their table order, their packages), never from a list of its
own."""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from ..errors import UserError
from .base import Solver

ENTRY_POINT_GROUP = "aros_bench.solvers"
_registry: dict[str, Callable[[], Solver]] = {}
_loaded = False
_facts: dict[str, tuple[str, ...]] = {}  # table_order() and packages(), until the registry changes


def register(name: str, factory: Callable[[], Solver]) -> None:
    """Add a solver under `name`; `factory()` builds the plugin object."""
    _registry[name] = factory
    _facts.clear()


def unregister(name: str) -> None:
    _registry.pop(name, None)
    _facts.clear()


def _builtin() -> None:
    from .ipopt import Ipopt

    register("ipopt", lambda: Ipopt("ipopt"))
    register("ipopt-lbfgs", lambda: Ipopt("ipopt-lbfgs", limited_memory=True))
    from . import (
        ampl,
        bonmin,
        cyipopt_solver,
        gurobi,
        nlopt_solvers,
        scip,
        scip_global,
        scipy_solvers,
        snopt,
        uno,
    )

    for module in (cyipopt_solver, snopt, bonmin, ampl, uno, nlopt_solvers, scipy_solvers):
        module.register_all(register)
    for module in (scip, scip_global, gurobi):
        module.register_all(register)


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _builtin()
    _loaded = True
    for entry in entry_points(group=ENTRY_POINT_GROUP):
        if entry.name not in _registry:
            register(entry.name, entry.load())


def names() -> list[str]:
    _load()
    return list(_registry)


def get(name: str) -> Solver:
    """The plugin for a name; `ampl:<exe>` gives one for any AMPL-protocol executable."""
    _load()
    if name.startswith("ampl:"):
        from .ampl import ampl_solver

        solver = ampl_solver(name)
        if solver is None:
            raise UserError(f"{name!r}: expected ampl:<executable>")
        return solver
    if name not in _registry:
        raise UserError(f"unknown solver {name!r}; known: {', '.join(_registry)}")
    return _registry[name]()


def solver_options(solver: str, overrides: dict[str, Any]) -> dict[str, Any]:
    """The options a solve of `solver` runs with: its plugin's defaults and these overrides, checked
    (an unknown key or a value of the wrong kind is a UserError). The one place options are judged."""
    return get(solver).options.merge(solver, overrides)


def plugins() -> list[Solver]:
    """A plugin object for every registered name, in the registry's order."""
    return [get(name) for name in names()]


def _declared() -> list[Solver]:
    """The registered plugins whose facts can be read: one whose factory fails (a broken
    third-party plugin) is left out here, so that it cannot break a table; it fails when run."""
    found = []
    for name in names():
        try:
            found.append(get(name))
        except Exception:
            continue
    return found


def table_order() -> tuple[str, ...]:
    """The rows of Tables 1–2 that have a declared place (each plugin's table_order, then its
    name); report/cells.py puts any other solver after these, alphabetically."""
    if "order" not in _facts:
        ranked = [(p.table_order, p.name) for p in _declared() if p.table_order is not None]
        _facts["order"] = tuple(name for _, name in sorted(ranked))
    return _facts["order"]


def packages() -> tuple[str, ...]:
    """Every package a registered plugin declares for provenance, each once, in the registry's
    order (store/records.py adds the harness's own and fixes the order records list them in)."""
    if "packages" not in _facts:
        _facts["packages"] = tuple(dict.fromkeys(name for p in _declared() for name in p.packages))
    return _facts["packages"]
