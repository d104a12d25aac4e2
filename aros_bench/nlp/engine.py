"""Pb on the compiled engine: the one-point functions (nlp/instant_rows.py), compiled to C once per robot
and object count and cached on disk (nlp/cache.py), mapped over the instance's instants and
assembled into the reduced NLP that the flat path would give (same rows, bounds and order).

`compile_instance` picks the engine: "c" for a Pb when a C compiler and a writable cache are at
hand, else the flat SX translation (one line says why); `AROS_BENCH_ENGINE=sx` forces the flat path.
A first compile for an object count says so on stderr first, with how long it should take
(nlp/compile_notice.py).
"""

from __future__ import annotations

import hashlib
import os
import time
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
from ..robot import barrett, chain, frames, kinematics
from ..robot import data as robot_data
from ..robot.data import Robot
from . import cache, compile_notice, instant_rows
from .assembly import Assembly, CompiledPoint, assemble, assembly
from .compiled import CompiledNLP, compile_model
from .instant_rows import (
    FUNCTION_NAMES,
    PointFunctions,
    PointShape,
    point_functions,
    robot_key,
)

ENGINE_ENV = "AROS_BENCH_ENGINE"
SELF_CHECK_TOL = 1e-12
PROBE_TOL = 1e-9  # relative to the sum of |outputs| a probe records


class EngineWarning(UserWarning):
    """The compiled engine is not available; the flat SX path runs instead."""


_LOADED: dict[tuple[str, int], CompiledPoint] = {}
_WARNED: set[str] = set()
RECIPE_MODULES = (
    instant_rows,
    rows,
    geometry,
    instance_module,
    kinematics,
    chain,
    barrett,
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
    """A hash of everything the generated C source depends on, cheap enough to find a cached engine
    without generating its source (the cache matches the compiler itself, when there is one)."""
    parts = [dist_version("casadi"), robot_key(robot), str(n_objects)]
    parts.extend(Path(module.__file__ or "").read_text() for module in RECIPE_MODULES)
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()


def _sizes(fn: ca.Function) -> list[list[int]]:
    return [[fn.nnz_in(i) for i in range(fn.n_in())], [fn.nnz_out(i) for i in range(fn.n_out())]]


def _outputs_at_check_point(fn: ca.Function) -> np.ndarray | None:
    """The function's outputs, end to end, at a fixed random point of its own sizes."""
    rng = np.random.default_rng(7)
    args = [rng.uniform(0.1, 1.0, fn.nnz_in(i)) for i in range(fn.n_in())]
    try:
        return np.concatenate([np.asarray(v).ravel(order="F") for v in fn.call(args)])
    except RuntimeError:
        return None


def _agrees(functions: PointFunctions, externals: list[ca.Function]) -> bool:
    """The library computes what the SX functions compute, at a fixed random point."""
    for reference, loaded in zip(functions.functions(), externals, strict=True):
        if _sizes(reference) != _sizes(loaded):  # another object count: casadi would refuse the call
            return False
        want, got = _outputs_at_check_point(reference), _outputs_at_check_point(loaded)
        if want is None or got is None:
            return False
        scale = max(1.0, float(np.max(np.abs(want), initial=0.0)))
        if not np.all(np.abs(want - got) <= SELF_CHECK_TOL * scale):
            return False
    return True


def _probe(fn: ca.Function) -> dict | None:
    """The function's sizes and two sums of its outputs at the check point: enough to tell its
    library from another one without building the functions it was made from."""
    got = _outputs_at_check_point(fn)
    if got is None:
        return None
    weights = np.random.default_rng(8).uniform(0.5, 1.5, got.size)
    return {"sizes": _sizes(fn), "sums": [float(weights @ got), float(np.abs(got).sum())]}


def _probes_match(externals: list[ca.Function], recorded: object) -> bool:
    """The library computes what it computed when it was checked (`recorded` in its manifest)."""
    if not isinstance(recorded, list) or len(recorded) != len(externals):
        return False
    try:
        for fn, want in zip(externals, recorded, strict=True):
            got = _probe(fn)
            if got is None or got["sizes"] != want["sizes"]:
                return False
            scale = max(1.0, abs(float(want["sums"][1])))
            if any(
                abs(g - float(w)) > PROBE_TOL * scale for g, w in zip(got["sums"], want["sums"], strict=True)
            ):
                return False
    except (KeyError, TypeError, ValueError, IndexError):
        return False
    return True


def _found(library: Path, manifest: dict, n_objects: int) -> CompiledPoint | None:
    """The library an entry found by its recipe holds, if its manifest is whole and the library
    still computes what it computed when it was checked against its functions."""
    try:
        shape = PointShape.from_json(manifest["shape"])
    except (KeyError, TypeError, ValueError):
        return None
    if shape.n_objects != n_objects:
        return None
    externals = _load(library)
    if externals is None or not _probes_match(externals, manifest.get("probes")):
        return None
    return CompiledPoint(shape, *externals[:3])


def _load(library: Path) -> list[ca.Function] | None:
    try:
        return [ca.external(name, str(library)) for name in FUNCTION_NAMES]
    except RuntimeError:
        return None


def compiled_point(robot: Robot, n_objects: int) -> CompiledPoint:
    """The one-point functions as compiled C, loaded once per process; EngineUnavailable if not.

    A cached entry made from the same recipe is loaded directly (and checked against what it
    computed when it was made); otherwise the functions are built, their C source generated and
    compiled (or found by its hash), and the library checked against the functions it was made from
    before it is used. A library that fails a check is removed (one line) and never used."""
    key = (robot_key(robot), n_objects)
    if key in _LOADED:
        return _LOADED[key]
    name = f"aros_point_{n_objects}"
    made_from = recipe(robot, n_objects)
    found = cache.lookup(name, made_from)
    if found is not None:
        if (loaded := _found(*found, n_objects)) is not None:
            _LOADED[key] = loaded
            return loaded
        cache.discard(found[0].parent, "its library failed the self-check its manifest records")
    identity = cache.compiler_identity()  # without a compiler, say so before building the functions
    began = time.perf_counter()
    functions = point_functions(robot, n_objects)
    source = _source(functions, name)
    compiles = not (cache.cache_dir() / cache.entry_name(name, source, identity)).is_dir()
    if compiles:
        compile_notice.say_compiling(key[0], n_objects)
    for _attempt in range(2):
        library = cache.library(name, source)
        timed = {compile_notice.COMPILE_S: round(time.perf_counter() - began, 1)} if compiles else {}
        externals = _load(library)
        if externals is not None and _agrees(functions, externals):
            # only a checked library is findable by its recipe
            probes = [_probe(fn) for fn in functions.functions()]
            made = {"shape": functions.shape.to_json(), "probes": probes, **timed}
            cache.annotate(library, made_from, made)
            _LOADED[key] = CompiledPoint(functions.shape, *externals[:3])
            return _LOADED[key]
        cache.discard(library.parent, "its library does not compute what its source does")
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
