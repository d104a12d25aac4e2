"""IPOPT as shipped in the casadi wheel: `ipopt` (exact Hessian) and `ipopt-lbfgs` (the paper's
setting, limited-memory Hessian).

Every override is checked in the parent before the first solve (OptionSpec, rules in base.py),
then shown to IPOPT itself (`casadi_probe`): casadi is asked the option's IPOPT type (an Integer,
Number or String option, or "No such IPOPT option") by building the solver on a one-variable
problem with the value `{}`, whose type mismatch casadi reports before IPOPT sees it; the value
must be of that type (an Integer one fits in 32 bits: casadi wraps larger ones), and then the
tiny problem is solved with it (print_level 1, under a second, output to a scratch log that is
deleted): IPOPT refuses a bad setting at the build ("Invalid options were detected", its reason in
the log) or, for a linear solver it cannot load, with Invalid_Option. The complaint quoted is
IPOPT's own line with its range or valid settings. An option naming a file (output_file) is written
by the probe too.

A re-solve that carries multipliers (CompiledNLP.lam_g0, the adaptive loop's rounds 2 …) is
warm-started with them and WARM_START's settings, each unless the options set it.

The time limit (CPU seconds) goes to IPOPT's max_cpu_time: IPOPT's own CPU clock (the user CPU of
the process since the solve began, getrusage), checked once per iteration (measured: with a
sleeping objective, IPOPT stopped at 0.7 s of CPU after 45 s of wall time; max_wall_time stopped it
after 0.8 s of wall time).
"""

from __future__ import annotations

import functools
import re
import tempfile
from importlib.metadata import version as dist_version
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .base import Claim, Limits, Solver, SolveResult, StatusMap, solver_output_to
from .describe import module_doc
from .options import KIND_NAMES, Option, OptionSpec, fits

if TYPE_CHECKING:  # casadi loads when a solve or a probe needs it, not to read this plugin's facts
    import casadi as ca

    from ..nlp.compiled import CompiledNLP

STATUS = StatusMap.table(
    "IPOPT return_status",
    [
        ("Solve_Succeeded", Claim.CONVERGED),
        (("Solved_To_Acceptable_Level", "Feasible_Point_Found"), Claim.ACCEPTABLE),
        ("Infeasible_Problem_Detected", Claim.INFEASIBLE),
        ("Maximum_Iterations_Exceeded", Claim.ITERATION_LIMIT),
        (("Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded"), Claim.TIME_LIMIT),
    ],
)
OPTIONS = (  # the ipopt and cyipopt plugins' own; IPOPT judges any other (OptionSpec rule 6)
    Option("tol", default=1e-8, doc="IPOPT's convergence tolerance"),
    Option("max_iter", default=3000, doc="IPOPT's iteration limit"),
    Option("acceptable_tol", float, doc="the tolerance of IPOPT's acceptable level"),
    Option("constr_viol_tol", float, doc="IPOPT's tolerance on the constraint violation"),
    Option("bound_relax_factor", float, doc="how far IPOPT relaxes the bounds"),
    Option("print_level", int, unset="5 (not recorded)", doc="the log's verbosity"),
    Option("mu_strategy", str, doc="IPOPT's barrier update: monotone, adaptive"),
    Option("linear_solver", str, doc="IPOPT's linear solver, e.g. mumps"),
    Option("nlp_scaling_method", str, doc="IPOPT's scaling of the problem"),
    Option("honor_original_bounds", str, doc="whether IPOPT puts its answer back into the bounds: yes, no"),
)
REFUSED = {
    "max_cpu_time": "set from the run's time limit (--time-limit, CPU seconds)",
    "max_wall_time": "refused: the run's time limit is CPU seconds (max_cpu_time); a wall-clock "
    "limit would make the verdict depend on the machine's load",
}
OTHERS = 'any option IPOPT has, e.g. hessian_approximation = "limited-memory"'
PROBE_TIME_S = 1.0
CASADI_KINDS = (('"is_int()"', int), ('"is_double()"', float), ('"is_string()"', str))
RANGE = re.compile(r"^\S+ <=? \(.*\) <=? \S+$")  # IPOPT's "0 <= (3000) <= +inf"
INT32 = 2**31
# A re-solve with rows added (the adaptive loop) starts from the last point and its multipliers,
# close to the barrier's end, unless the options say otherwise (docs/continuous.md §1).
WARM_START = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-6,
    "warm_start_bound_push": 1e-9,
    "warm_start_bound_frac": 1e-9,
    "warm_start_slack_bound_push": 1e-9,
    "warm_start_slack_bound_frac": 1e-9,
    "warm_start_mult_bound_push": 1e-9,
}


def complaint(log: str) -> str:
    """IPOPT's (or Bonmin's, which shares IPOPT's options code) own words on a refused option: its
    first bad-setting line (else its first error line), with the range or the valid settings it
    prints after it."""
    lines = [line.strip() for line in log.splitlines() if line.strip()]
    found = next((i for i, line in enumerate(lines) if "is not a valid setting" in line), None)
    if found is None:  # no bad setting: a bad type, or an exception
        found = next(
            (i for i, line in enumerate(lines) if re.search(r"Tried to|Exception message", line)), None
        )
    if found is None:
        return ""
    text = lines[found].replace(" Check the option documentation.", "")
    rest = lines[found + 1 : found + 40]
    limits = next((line for line in rest if RANGE.match(line)), None)
    if limits:
        return f"{text} ({limits})"
    if "Valid Settings:" in rest:
        start = rest.index("Valid Settings:") + 1
        names = [line.split()[0] for line in rest[start:] if not line.startswith("Default:")]
        return f"{text} (valid: {', '.join(names[:12])})"
    return text


def casadi_attempt(plugin: str, settings: dict[str, Any]) -> tuple[str, str, str]:
    """Build casadi's nlpsol `plugin` on min (x − 1)², −10 ≤ x ≤ 10 with these settings and solve it,
    all output to a scratch log: (casadi's error or "", the log, the return status or "")."""
    import casadi as ca

    x = ca.SX.sym("x")
    error = status = ""
    with tempfile.TemporaryDirectory(prefix="aros-probe-") as folder:
        log = Path(folder) / "probe.log"
        with solver_output_to(log):
            try:
                solver = ca.nlpsol(
                    "probe", plugin, {"x": x, "f": (x - 1) ** 2}, {"print_time": False, **settings}
                )
                solver(x0=0.0, lbx=-10.0, ubx=10.0)
                status = str(solver.stats().get("return_status", ""))
            except RuntimeError as exc:
                error = str(exc)
        return error, log.read_text(errors="replace"), status


@functools.cache
def casadi_kind(plugin: str, key: str) -> type | None:
    """The type casadi gives the option `plugin`.key (int, float, str), None for no such option,
    `object` when it cannot tell."""
    error, _, _ = casadi_attempt(plugin, {f"{plugin}.{key}": {}})
    if re.search(r"No such \w+ option", error):
        return None
    return next((kind for marker, kind in CASADI_KINDS if marker in error), object)


def casadi_eval_s(stats: dict[str, Any]) -> float | None:
    """CPU casadi spent in the problem's functions (f, g, their derivatives), s."""
    times = [float(v) for k, v in stats.items() if k.startswith("t_proc_nlp_")]
    return sum(times) if times else None


def casadi_probe(plugin: str, solver: str, key: str, value: Any, settings: dict[str, Any]) -> str | None:
    """None when casadi's `plugin` takes `key` = value (its type, then a tiny solve), else why not."""
    kind = casadi_kind(plugin, key)
    if kind is None:
        return f"unknown option: {solver} has no option {key!r}"
    if kind is not object and not (fits(kind, value) and (kind is not int or -INT32 <= value < INT32)):
        return f"takes {KIND_NAMES[kind]} ({solver}'s type for {key})"
    error, log, status = casadi_attempt(plugin, {**settings, f"{plugin}.{key}": value})
    if error or status == "Invalid_Option":
        last = error.strip().splitlines()[-1].split(": ", 1)[-1] if error else status
        return f"refused by {solver}: {complaint(log) or last}"
    return None


def ipopt_version() -> str:
    """IPOPT's version from the library file the casadi wheel ships (libipopt.so.3.14.19)."""
    import casadi as ca

    libraries = sorted(Path(ca.__file__).parent.glob("libipopt.so.*.*"))
    found = libraries[-1].name.removeprefix("libipopt.so.") if libraries else "unknown"
    return f"{found} (casadi {dist_version('casadi')})"


class Ipopt(Solver):
    family = "ipopt"
    packages = ("casadi",)
    status_map = STATUS

    def __init__(self, name: str = "ipopt", limited_memory: bool = False):
        self.name = name
        self.limited_memory = limited_memory
        self.table_order = 10 if limited_memory else 20
        self.paper_row = (
            "IPOPT as the paper ran it (L-BFGS Hessian)" if limited_memory else "— (exact Hessian)"
        )
        refused = dict(REFUSED)
        if limited_memory:
            refused["hessian_approximation"] = f"set by {name} itself (limited-memory)"
        self.options = OptionSpec.declare(
            *OPTIONS, probe=self.probe, refused=refused, others=OTHERS, owner="IPOPT"
        )

    def probe(self, key: str, value: Any) -> str | None:
        """IPOPT's own verdict on one option (OptionSpec rule 6), with this plugin's settings."""
        import casadi as ca

        if not ca.has_nlpsol("ipopt"):
            raise ImportError("casadi has no ipopt plugin")
        settings: dict[str, Any] = {"ipopt.print_level": 1, "ipopt.sb": "yes"}
        settings["ipopt.max_wall_time"] = PROBE_TIME_S
        if self.limited_memory:
            settings["ipopt.hessian_approximation"] = "limited-memory"
        return casadi_probe("ipopt", "IPOPT", key, value, settings)

    def available(self) -> tuple[bool, str]:
        import casadi as ca

        return (True, "") if ca.has_nlpsol("ipopt") else (False, "casadi has no ipopt plugin")

    def version(self) -> str | None:
        return ipopt_version()

    def _build(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> ca.Function:
        import casadi as ca

        settings = {f"ipopt.{k}": v for k, v in options.items()}
        settings.setdefault("ipopt.print_level", 5)
        settings["ipopt.max_cpu_time"] = float(limits.time_s)
        if self.limited_memory:
            settings["ipopt.hessian_approximation"] = "limited-memory"
        if nlp.lam_g0 is not None:
            for key, value in WARM_START.items():
                settings.setdefault(f"ipopt.{key}", value)
        settings["print_time"] = False
        with solver_output_to(limits.log_path):
            problem, derivatives = nlp.casadi_problem()
            return ca.nlpsol("ipopt", "ipopt", problem, {**settings, **derivatives})

    def setup(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> None:
        """Build the solver object once; it takes our derivatives (CompiledNLP.casadi_problem)."""
        self._built = (nlp.callbacks, self._build(nlp, options, limits))

    def solve(self, nlp: CompiledNLP, options: dict[str, Any], limits: Limits) -> SolveResult:
        built = getattr(self, "_built", None)
        solver = built[1] if built and built[0] is nlp.callbacks else self._build(nlp, options, limits)
        warm: dict[str, Any] = {"lam_g0": nlp.lam_g0, "lam_x0": nlp.lam_x0} if nlp.lam_g0 is not None else {}
        with solver_output_to(limits.log_path):
            solution = solver(x0=nlp.x0, lbx=nlp.lbx, ubx=nlp.ubx, lbg=nlp.lbg, ubg=nlp.ubg, **warm)
        stats = solver.stats()
        status = stats.get("return_status", "unknown")
        evaluations = {
            key: int(stats[f"n_call_nlp_{name}"])
            for key, name in (("f", "f"), ("g", "g"), ("jac", "jac_g"), ("hess", "hess_l"))
            if f"n_call_nlp_{name}" in stats
        }
        return SolveResult(
            x=np.asarray(solution["x"], dtype=float).ravel(),
            claim=STATUS.claim(status),
            solver_status=status,
            iterations=int(stats.get("iter_count", 0)),
            evaluations=evaluations,
            eval_s=casadi_eval_s(stats),
            lam_g=np.asarray(solution["lam_g"], dtype=float).ravel(),
            lam_x=np.asarray(solution["lam_x"], dtype=float).ravel(),
        )


__doc__ = module_doc(__doc__, Ipopt("ipopt"), Ipopt("ipopt-lbfgs", limited_memory=True))
