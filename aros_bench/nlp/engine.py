"""Pb on the compiled engine: the one-point functions (nlp/point.py), compiled to C once per robot
and object count and cached on disk (nlp/cache.py), mapped over the instance's instants and
assembled into the reduced NLP that the flat path would give (same rows, bounds and order).

`compile_instance` picks the engine: "c" for a Pb when a C compiler and a writable cache are at
hand, else the flat SX translation (one line says why); `AROS_BENCH_ENGINE=sx` forces the flat path.
"""

from __future__ import annotations

import hashlib
import os
import warnings
from importlib.metadata import version as dist_version
from pathlib import Path

import casadi as ca
import numpy as np

from ..errors import UserError
from ..models import geometry, rows
from ..models.pyomo_model import ProblemModel
from ..problem import instance as instance_module
from ..problem import motion
from ..robot import data as robot_data
from ..robot import frames, kinematics
from ..robot.data import Robot
from . import cache, point
from .assembly import Assembly, CompiledPoint, assemble, assembly
from .compiled import CompiledNLP, compile_model
from .point import (
    FUNCTION_NAMES,
    PointFunctions,
    PointShape,
    point_functions,
    robot_key,
)

ENGINE_ENV = "AROS_BENCH_ENGINE"
SELF_CHECK_TOL = 1e-12


class EngineWarning(UserWarning):
    """The compiled engine is not available; the flat SX path runs instead."""


_LOADED: dict[tuple[str, int], CompiledPoint] = {}
_WARNED: set[str] = set()
RECIPE_MODULES = (
    point,
    rows,
    geometry,
    instance_module,
    kinematics,
    frames,
    robot_data,
    motion,
)  # the C's makings


def _source(functions: PointFunctions, name: str) -> str:
    generator = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    for fn in functions.functions():
        generator.add(fn)
    return generator.dump()


def recipe(robot: Robot, n_objects: int) -> str:
    """A hash of everything the generated C source depends on (and of the compiler), cheap enough
    to find a cached engine without generating its source."""
    parts = [dist_version("casadi"), robot_key(robot), str(n_objects), cache.compiler_identity()]
    parts.extend(Path(module.__file__ or "").read_text() for module in RECIPE_MODULES)
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _agrees(functions: PointFunctions, externals: list[ca.Function]) -> bool:
    """The library computes what the SX functions compute, at a fixed random point."""
    rng = np.random.default_rng(7)
    for reference, loaded in zip(functions.functions(), externals, strict=True):
        args = [rng.uniform(0.1, 1.0, reference.nnz_in(i)) for i in range(reference.n_in())]
        want = np.concatenate([np.asarray(v).ravel(order="F") for v in reference.call(args)])
        got = np.concatenate([np.asarray(v).ravel(order="F") for v in loaded.call(args)])
        if want.shape != got.shape or not np.all(
            np.abs(want - got) <= SELF_CHECK_TOL * max(1.0, float(np.max(np.abs(want), initial=0.0)))
        ):
            return False
    return True


def _load(library: Path) -> list[ca.Function] | None:
    try:
        return [ca.external(name, str(library)) for name in FUNCTION_NAMES]
    except RuntimeError:
        return None


def compiled_point(robot: Robot, n_objects: int) -> CompiledPoint:
    """The one-point functions as compiled C, loaded once per process; EngineUnavailable if not.

    A cached entry made from the same recipe is loaded directly; otherwise the functions are built,
    their C source generated and compiled (or found by its hash), and the library checked against
    the functions it was made from before it is used."""
    key = (robot_key(robot), n_objects)
    if key in _LOADED:
        return _LOADED[key]
    name = f"aros_point_{n_objects}"
    made_from = recipe(robot, n_objects)
    found = cache.lookup(name, made_from)
    if found is not None and (externals := _load(found[0])) is not None:
        try:
            shape = PointShape.from_json(found[1]["shape"])
        except (KeyError, TypeError, ValueError):  # an old or damaged manifest: build as if not found
            shape = None
        if shape is not None:
            _LOADED[key] = CompiledPoint(shape, *externals[:3])
            return _LOADED[key]
    functions = point_functions(robot, n_objects)
    source = _source(functions, name)
    for _attempt in range(2):
        library = cache.library(name, source)
        externals = _load(library)
        if externals is not None and _agrees(functions, externals):
            # only a checked library is findable by its recipe
            cache.annotate(library, {"recipe": made_from, "shape": functions.shape.to_json()})
            _LOADED[key] = CompiledPoint(functions.shape, *externals[:3])
            return _LOADED[key]
        cache.discard(library.parent)  # a bad entry is rebuilt, never used
    raise cache.EngineUnavailable(f"the compiled engine in {cache.cache_dir()} disagrees with its source")


def wanted_engine() -> str:
    return "sx" if os.environ.get(ENGINE_ENV, "").strip().lower() == "sx" else "c"


def compile_instance(problem: ProblemModel) -> CompiledNLP:
    """The instance's NLP on the compiled engine when it can run here, else the flat SX path."""
    instance = problem.instance
    if instance.part == "b" and wanted_engine() == "c":
        try:
            return engine_nlp(problem)
        except UserError:  # the problem itself (presolve found it infeasible as posed)
            raise
        except (cache.EngineUnavailable, OSError, RuntimeError, KeyError, ValueError, AssertionError) as exc:
            why = (
                str(exc)
                if isinstance(exc, cache.EngineUnavailable)
                else f"the compiled engine failed ({exc})"
            )
            if why not in _WARNED:
                _WARNED.add(why)
                warnings.warn(
                    f"{why}; evaluating with casadi's SX virtual machine", EngineWarning, stacklevel=2
                )
    return compile_model(problem.model, instance.name)


def engine_nlp(problem: ProblemModel) -> CompiledNLP:
    scene = problem.instance.scene
    return assemble(assembly(problem, compiled_point(scene.robot, len(scene.obstacles) + 1)), [])


def instance_assembly(problem: ProblemModel) -> Assembly:
    """A Pb laid out on its one-point functions, for NLPs with rows beyond the grid's (the adaptive
    working set): compiled when it can be, else the SX functions themselves (engine "sx")."""
    scene = problem.instance.scene
    n_objects = len(scene.obstacles) + 1
    if wanted_engine() == "c":
        try:
            return assembly(problem, compiled_point(scene.robot, n_objects), "c")
        except (cache.EngineUnavailable, OSError, RuntimeError, KeyError, ValueError, AssertionError):
            pass  # compile_instance has said why, once
    functions = point_functions(scene.robot, n_objects)
    return assembly(
        problem, CompiledPoint(functions.shape, functions.rows, functions.jac, functions.hess), "sx"
    )
