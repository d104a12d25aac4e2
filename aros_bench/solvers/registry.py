"""The solver registry: built-in plugins, plugins from the entry-point group
`aros_bench.solvers`, and any that tests register directly."""

from __future__ import annotations

from collections.abc import Callable
from importlib.metadata import entry_points
from typing import Any

from ..errors import UserError
from .base import Solver

ENTRY_POINT_GROUP = "aros_bench.solvers"
_registry: dict[str, Callable[[], Solver]] = {}
_loaded = False


def register(name: str, factory: Callable[[], Solver]) -> None:
    """Add a solver under `name`; `factory()` builds the plugin object."""
    _registry[name] = factory


def unregister(name: str) -> None:
    _registry.pop(name, None)


def _builtin() -> None:
    from .ipopt import Ipopt

    register("ipopt", lambda: Ipopt("ipopt"))
    register("ipopt-lbfgs", lambda: Ipopt("ipopt-lbfgs", limited_memory=True))
    from . import ampl, bonmin, cyipopt_solver, nlopt_solvers, scip, scipy_solvers, snopt, uno

    for module in (cyipopt_solver, snopt, bonmin, ampl, uno, nlopt_solvers, scipy_solvers, scip):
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
