"""Solver options (issue 10, items 8 and 14): ranges, not only types, and any option the solver
itself accepts, all judged in the parent before the first solve (solvers/base.py OptionSpec)."""

from __future__ import annotations

import json
import math
import re

import pytest
from support.cli import Ran, aros, assert_one_line_exit_2
from support.hs071 import F_STAR, hs071

from aros_bench.errors import UserError
from aros_bench.solvers import registry
from aros_bench.solvers.ampl import AmplSolver
from aros_bench.solvers.base import Claim, Limits, OptionSpec
from aros_bench.solvers.registry import solver_options

NAMES = registry.names()


def usable(name: str):
    solver = registry.get(name)
    ok, why = solver.available()
    if not ok:
        pytest.skip(f"{name}: {why}")
    return solver


def refused(name: str, options: dict, *words: str) -> str:
    """The one-line UserError solver_options gives, checked to name solver.key and `words`."""
    with pytest.raises(UserError) as caught:
        solver_options(name, options)
    text = str(caught.value)
    assert "\n" not in text, text
    for key in options:
        assert f"{name}.{key}" in text, text
    for word in words:
        assert word in text, text
    return text


def run(tmp_path, *options: str) -> Ran:
    """`aros-bench run` of P1a with ipopt and these --option values."""
    argv = ["run", "--problem", "P1a", "--solver", "ipopt", "--out", str(tmp_path / "o")]
    for option in options:
        argv += ["--option", option]
    return aros(*argv)


# item 8: ranges ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("option", "words"),
    [
        ("ipopt.max_iter=-5", ("ipopt.max_iter", "-5", ">= 0")),
        ("ipopt.tol=nan", ("ipopt.tol", "nan", "finite")),
        ("ipopt.tol=inf", ("ipopt.tol", "inf", "finite")),
        ("ipopt.no_such_option=1", ("ipopt.no_such_option", "unknown option")),
    ],
    ids=["ipopt.max_iter=-5", "ipopt.tol=nan", "ipopt.tol=inf", "ipopt.no_such_option=1"],
)
def test_bad_option_is_one_line_and_exit_2(tmp_path, option, words):
    assert_one_line_exit_2(run(tmp_path, option), *words)
    out = tmp_path / "o"
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("name", NAMES)
def test_every_declared_number_has_a_range(name):
    """Rule 4 for every plugin: a declared numeric option below its lower bound (0, or the plugin's
    declared exception) is refused, and nan/inf are refused for every one."""
    solver = usable(name)
    spec = solver.options
    if type(spec) is not OptionSpec:  # AnyOptions (ampl:<exe>, couenne): no declared keys
        refused(name, {"some_option": math.nan}, "finite")
        return
    kinds = {key: type(value) for key, value in spec.defaults.items()} | spec.kinds
    numeric = sorted(key for key, kind in kinds.items() if kind in (int, float))
    assert numeric, f"{name} declares no numeric option"
    for key in numeric:
        low = spec.bounds.get(key, (0, math.inf))[0]
        refused(name, {key: int(low) - 1}, "must be")
        refused(name, {key: math.nan}, "nan", "finite")
        refused(name, {key: -math.inf}, "finite")


def test_declared_exceptions():
    usable("scip")
    assert solver_options("scip", {"node_limit": -1})["node_limit"] == -1  # SCIP's "no limit"
    refused("scip", {"node_limit": -2}, ">= -1")
    usable("snopt")
    refused("snopt", {"scale_option": 3}, "[0, 2]")


def test_any_options_refuse_what_is_not_a_finite_scalar():
    options = AmplSolver("ripopt").options
    for bad in (math.nan, math.inf, [1, 2], {"a": 1}):
        with pytest.raises(UserError, match=r"ampl:ripopt\.tol"):
            options.merge("ampl:ripopt", {"tol": bad})
    assert options.merge("ampl:ripopt", {"tol": -1.5}) == {"tol": -1.5}  # no range: not declared


def test_declared_kinds_without_a_default():
    usable("nlopt-auglag")
    refused("nlopt-auglag", {"xtol_rel": "abc"}, "takes a number")
    refused("nlopt-auglag", {"local_maxeval": 2.5}, "takes an integer")
    usable("snopt")
    refused("snopt", {"major_iterations_limit": 2.5}, "takes an integer")
    usable("bonmin")
    refused("bonmin", {"algorithm": 1}, "takes a string")


# item 14: any option the solver accepts ---------------------------------------------------------
def test_hessian_approximation_is_accepted_and_recorded(tmp_path):
    assert run(tmp_path, "ipopt.hessian_approximation=limited-memory").code == 0
    lines = (tmp_path / "o" / "records.jsonl").read_text().splitlines()
    assert len(lines) == 1
    record = json.loads(lines[0])
    assert record["options"]["hessian_approximation"] == "limited-memory"
    assert record["status"] in ("optimal", "feasible"), record["status"]
    log = (tmp_path / "o" / "logs" / "P1a_ipopt_s0_r0.log").read_text()
    assert re.search(r"Number of Lagrangian Hessian evaluations\s+= 0\n", log)  # IPOPT took it


# plugin → (accepted, refused with these words); keys not declared by the plugin unless noted
PROBED = {
    "ipopt": (
        [{"hessian_approximation": "limited-memory"}, {"obj_scaling_factor": -1.0}, {"tol": 1}],
        [
            ({"no_such_option": 1}, "unknown option"),
            ({"limited_memory_max_history": -1}, "0 <= (6) <= +inf"),  # IPOPT's own range
            ({"limited_memory_max_history": 2.5}, "takes an integer"),  # IPOPT's own type
            ({"limited_memory_max_history": 2**32 + 6}, "takes an integer"),  # casadi would wrap it
            ({"mu_strategy": "bogus"}, "monotone, adaptive"),  # declared key, IPOPT's valid settings
            ({"tol": 0}, "not a valid setting"),  # ≥ 0 passes, IPOPT wants > 0
            ({"print_level": 13}, "0 <= (5) <= 12"),
            ({"max_wall_time": 5.0}, "time limit"),
        ],
    ),
    "ipopt-lbfgs": (
        [{"limited_memory_max_history": 10}],
        [({"no_such_option": 1}, "unknown option"), ({"hessian_approximation": "exact"}, "ipopt-lbfgs")],
    ),
    "cyipopt": (
        [{"hessian_approximation": "limited-memory"}, {"tol": 1}],
        [
            ({"no_such_option": 1}, "unknown option"),
            ({"limited_memory_max_history": -1}, "0 <= (6) <= +inf"),
            ({"limited_memory_max_history": 2.5}, "of type Integer"),
            ({"tol": 0}, "not a valid setting"),
            ({"max_wall_time": 5.0}, "time limit"),
        ],
    ),
    "bonmin": (
        [{"bb_log_level": 0}, {"algorithm": "B-OA"}],
        [
            ({"no_such_option": 1}, "unknown option"),
            ({"bb_log_level": 9}, "0 <= (1) <= 5"),
            ({"algorithm": "B-XX"}, "B-BB"),
            ({"max_cpu_time": 5.0}, "time limit"),
        ],
    ),
    "uno-filtersqp": (
        [{"globalization_mechanism": "TR"}, {"primal_tolerance": 1}],
        [({"no_such_option": 1}, "unknown option"), ({"logger": 3}, "not of type int")],
    ),
    "scip": (
        [{"limits/solutions": 1}, {"heuristics/rens/freq": -1}],  # a negative one, not declared
        [
            ({"no_such_option": 1}, "unknown option"),
            ({"limits/gap": -1.0}, "Must be in range"),
            ({"lp/initalgorithm": "z"}, "Must be in set"),
            ({"lp/presolving": 1}, "takes true or false"),
            ({"limits/solutions": 2.5}, "takes an integer"),
            ({"limits/time": 5.0}, "time limit"),
        ],
    ),
    "scipy-slsqp": (
        [{"eps": 1e-8}, {"disp": True}],
        [({"no_such_option": 1}, "unknown option"), ({"verbose": 1}, "unknown option")],
    ),
    "scipy-trust-constr": (
        [{"verbose": 0}, {"initial_constr_penalty": 2.0}],
        [
            ({"no_such_option": 1}, "unknown option"),
            ({"factorization_method": "bogus"}, "refused by scipy"),
            ({"callback": 1}, "time limit"),
        ],
    ),
}


@pytest.mark.parametrize("name", sorted(PROBED))
def test_solver_judges_undeclared_options(name, capfd):
    usable(name)
    accepted, rejected = PROBED[name]
    for options in accepted:
        assert solver_options(name, options).items() >= options.items()
    for options, words in rejected:
        refused(name, options, words)
    out, err = capfd.readouterr()
    assert out == err == "", (out, err)  # probes print nothing, at the file-descriptor level


def test_cyipopt_solves_with_an_integer_tolerance(tmp_path):
    """cyipopt picks IPOPT's setter by the Python type: tol = 1 (a TOML integer) failed in the solve."""
    solver = usable("cyipopt")
    nlp = hs071()
    options = solver_options("cyipopt", {"tol": 1, "acceptable_tol": 1})
    result = solver.solve(nlp, options, Limits(time_s=30.0, log_path=tmp_path / "cyipopt.log"))
    assert result.claim in (Claim.CONVERGED, Claim.ACCEPTABLE), result.solver_status
    assert nlp.f(result.x) == pytest.approx(F_STAR, rel=1e-2)


LIMITED_MEMORY = re.compile(r"nonzeros in Lagrangian Hessian\.+:\s+0\n")  # IPOPT's log
# an option no plugin declares, accepted through the probe; what shows the solve handed it over
REACHES = {
    "uno-filtersqp": ({"logger": "SILENT"}, lambda result, log: log == ""),
    "bonmin": ({"bb_log_level": 0}, lambda result, log: "Cbc3007W" not in log and "NLP0014I" in log),
    "scip": ({"limits/solutions": 1}, lambda result, log: result.solver_status == "sollimit"),
    "scipy-trust-constr": ({"verbose": 2}, lambda result, log: "| niter |" in log),
    "ipopt": (
        {"hessian_approximation": "limited-memory"},
        lambda result, log: LIMITED_MEMORY.search(log) is not None,
    ),
    "cyipopt": (
        {"hessian_approximation": "limited-memory"},
        lambda result, log: LIMITED_MEMORY.search(log) is not None,
    ),
}


@pytest.mark.parametrize("name", sorted(REACHES))
def test_undeclared_option_reaches_the_solver(name, tmp_path):
    solver = usable(name)
    options, acted = REACHES[name]
    nlp = hs071()
    log = tmp_path / "solver.log"
    result = solver.solve(nlp, solver_options(name, options), Limits(time_s=30.0, log_path=log))
    text = log.read_text(errors="replace") if log.exists() else ""
    assert acted(result, text), (result.claim, result.solver_status, text[-500:])


# the mechanism ----------------------------------------------------------------------------------
def test_probe_is_asked_once_per_solver_key_and_value():
    asked = []

    def probe(key, value):
        asked.append((key, value))
        return None if key in ("good", "n") else "unknown option: no such thing"

    spec = OptionSpec({"n": 1}, probe=probe)
    for _ in range(3):
        assert spec.merge("probe-test", {"good": 1, "n": 2}) == {"n": 2, "good": 1}
    assert asked == [("good", 1), ("n", 2)]
    with pytest.raises(UserError, match=r"^option probe-test\.bad = 'x': unknown option"):
        spec.merge("probe-test", {"bad": "x"})
    spec.merge("probe-test", {"good": 1.0})  # another type, another question
    assert asked[-1] == ("good", 1.0) and len(asked) == 4


def test_probe_that_cannot_load_its_solver():
    def probe(key, value):
        raise ImportError("no module named nothere")

    spec = OptionSpec({"n": 1}, frozenset({"m"}), probe=probe)
    assert spec.merge("gone", {"n": 2, "m": "x"}) == {"n": 2, "m": "x"}  # declared: rules 1–4 only
    with pytest.raises(UserError, match="cannot be checked"):
        spec.merge("gone", {"other": 1})
    with pytest.raises(UserError, match=">= 0"):
        spec.merge("gone", {"n": -1})
