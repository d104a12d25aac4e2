"""`--grid adaptive`: Pb as the semi-infinite program it is, solved by an exchange method around
any solver plugin (docs/continuous.md §1).

Round 1 solves the starting grid. After each round the rows are scanned in τ (the one-point
functions on τ = j/1000 and every instant in use), each local minimum of each row that is violated
or nearly active is located precisely (parabolic steps), and those (τ, sphere, object) rows join a
working set that only grows; the next round re-solves, warm-started from the last point. The loop
stops when the scan finds no row violated (the proof on all of [0, 1] is then the judgement's
certificate, models/certificate.py, computed once, in judge/), when a round fails (after one cold
retry), when the time runs out, when nothing new is found, or at `max_rounds`.
The time is the job's CPU limit, spent by the whole loop (rounds, builds and scans): each round's
solver gets what is left of it.
"""

from __future__ import annotations

import dataclasses
import resource
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..models.certificate import CERTIFY_TOL
from ..models.feasibility import FEAS_TOL
from ..models.margins import JOINT_HIGH, JOINT_LOW, Evaluate, RowKey, local_minima, object_names
from ..models.pyomo_model import with_working_rows
from ..models.rows import WORKING_MARGIN, working_row_index
from ..nlp.assembly import Extra, assemble, grid_rows
from ..nlp.prepared import Prepared, full_x, prepared_for
from ..problem.instance import Instance
from ..problem.motion import time_grid
from ..solvers.base import Claim, Limits, Solver, SolveResult

ADAPTIVE_DT = 0.1  # s: the starting grid when none is given
FIRST_DT = 0.05  # s: round 1 solves this finer fixed grid when the starting grid is coarser
MAX_ROUNDS = 30
MAX_ROUNDS_LIMIT = 1000  # more is not a round limit but a typo
SCAN_POINTS = 1000  # τ = j/1000 between the instants in use
NEAR_MARGIN = 3e-2  # a local minimum below 1 + this is nearly active: worth a row …
NEAR_SLACK_RAD = 1e-3
SPACING = 1e-2  # … unless the working set holds that row within this distance in τ
HOLE = 0.3  # a clearance row below 1 − this is a hole to fill, not a dip to pin
SAME_TAU = 1e-9  # a row this close to one already held is that row
NEIGHBOURS: tuple[float, ...] = (5e-4, 1e-3, 2e-3, 4e-3)  # a drifting row gets twins this far either side


@dataclass
class Rounds:
    """What the loop did: the final round's result and the totals over all rounds."""

    result: SolveResult | None
    x: np.ndarray | None  # free variables of the last round that could be built on
    keys: list[RowKey]
    rounds: int
    rows_final: int
    engine: str
    cpu_s: float = 0.0
    wall_s: float = 0.0
    build_s: float = 0.0
    check_s: float = 0.0
    eval_s: float | None = None
    clean: bool = False  # the last round's scan found no row violated (the loop's own stop)
    stop: str = ""  # why the loop ended, when it was not a clean scan
    timed_out: bool = False  # the job's time limit ended the loop
    solved_rows: int = 0  # the working-set rows (a prefix of keys) that x was solved with
    iterations: int | None = None  # summed over rounds
    evaluations: dict[str, int] = field(default_factory=dict)  # summed over rounds


def extras(prepared: Prepared, keys: list[RowKey]) -> list[Extra]:
    """The working set as extra rows of the NLP (clearances at 1 + WORKING_MARGIN)."""
    instance = prepared.instance
    robot = instance.scene.robot
    found = []
    for k, key in enumerate(keys, start=1):
        row = working_row_index(instance, key.sphere, key.object)
        low, high = 1.0 + WORKING_MARGIN, np.inf
        if key.object == JOINT_LOW:
            low = float(robot.theta_min_rad[key.sphere - 1])
        elif key.object == JOINT_HIGH:
            low, high = -np.inf, float(robot.theta_max_rad[key.sphere - 1])
        found.append(Extra(key.tau, row, low, high, f"working[{k}]"))
    return found


def _held(keys: list[RowKey], key: RowKey, within: float) -> bool:
    return any(
        k.sphere == key.sphere and k.object == key.object and abs(k.tau - key.tau) < within for k in keys
    )


def new_rows(found: list[tuple[RowKey, float]], keys: list[RowKey]) -> list[RowKey]:
    """The rows to add: each local minimum where a row is violated (beyond what the certificate
    accepts), or nearly active where the working set has no such row close by; never one held."""
    chosen: list[RowKey] = []
    for key, value in found:
        if key.is_joint:
            broken, near = value < -CERTIFY_TOL, value < NEAR_SLACK_RAD
        else:
            broken, near = value < 1.0 - CERTIFY_TOL, value < 1.0 + NEAR_MARGIN
        held = [*keys, *chosen]
        if _held(held, key, SAME_TAU):
            continue
        if broken or (near and not _held(held, key, SPACING)):
            chosen.append(key)
            drifting = _held(keys, key, SPACING)  # its minimum moved from a row held close by
            for offset in NEIGHBOURS if drifting else ():
                for tau in (key.tau - offset, key.tau + offset):
                    twin = RowKey(tau, key.sphere, key.object)
                    if 0.0 < tau < 1.0 and not _held([*keys, *chosen], twin, SAME_TAU):
                        chosen.append(twin)
    return chosen


def fill_holes(
    instance: Instance,
    margins: np.ndarray,
    taus: np.ndarray,
    found: list[tuple[RowKey, float]],
    held: list[RowKey],
) -> list[RowKey]:
    """Rows across each hole: where a clearance row is violated by more than HOLE, its minimum
    would only move within the hole, so rows go in every SPACING over the stretch of τ where the
    row is below 1 (one exchange instead of a round per move). `margins`: the scan's clearance
    rows at `taus` (objects × spheres × len(taus))."""
    names = object_names(instance)
    chosen: list[RowKey] = []
    for key, value in found:
        if key.is_joint or value >= 1.0 - HOLE:
            continue
        row = margins[names.index(key.object), key.sphere - 1]
        below = row < 1.0
        centre = int(np.searchsorted(taus, key.tau).clip(0, taus.size - 1))
        low = high = centre
        while low > 0 and below[low - 1]:
            low -= 1
        while high < taus.size - 1 and below[high + 1]:
            high += 1
        for tau in np.arange(taus[low], taus[high] + 1e-12, SPACING):
            twin = RowKey(float(tau), key.sphere, key.object)
            if 0.0 < tau < 1.0 and not _held([*held, *chosen], twin, SPACING / 2):
                chosen.append(twin)
    return chosen


def _violated(found: list[tuple[RowKey, float]]) -> bool:
    return any((v < -CERTIFY_TOL) if k.is_joint else (v < 1.0 - CERTIFY_TOL) for k, v in found)


def scan_taus(keys: list[RowKey], base_taus: np.ndarray) -> np.ndarray:
    """Where a round's rows are scanned: τ = j/1000, the grid and the working set."""
    dense = np.arange(SCAN_POINTS + 1) / SCAN_POINTS
    return np.unique(np.concatenate([dense, base_taus, [k.tau for k in keys]]))


def unusable(result: SolveResult, nlp) -> str:
    """Why a round's answer cannot be built on ("" when it can): no finite point, or neither a
    convergence claim nor a point that meets the round's own rows (an iteration limit or a
    solver's vague failure with a feasible point goes on; time limits and infeasibility do not)."""
    x = result.x
    if x is None or len(x) != nlp.n or not np.all(np.isfinite(x)):
        return "no usable point"
    if result.claim == Claim.CONVERGED:
        return ""
    if result.claim in (Claim.ACCEPTABLE, Claim.ITERATION_LIMIT, Claim.FAILED) and meets_rows(nlp, x):
        return ""
    return f"did not converge ({result.solver_status})"


def meets_rows(nlp, x: np.ndarray) -> bool:
    """The round's rows and bounds hold at x within FEAS_TOL (scaled as the records scale them).
    Infinite bounds are no rows; a row that is not a finite number does not hold."""
    x = np.asarray(x, dtype=float)
    g = nlp.g(x)
    if not np.all(np.isfinite(g)):
        return False
    return all(
        bool(np.all(scaled_excess(value, lower, upper) <= FEAS_TOL))
        for value, lower, upper in ((g, nlp.lbg, nlp.ubg), (x, nlp.lbx, nlp.ubx))
    )


def scaled_excess(value: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """How far each finite bound is exceeded (≤ 0 where it holds), over max(1, |bound|)."""
    low, up = np.isfinite(lower), np.isfinite(upper)
    return np.concatenate(
        [
            (lower[low] - value[low]) / np.maximum(1.0, np.abs(lower[low])),
            (value[up] - upper[up]) / np.maximum(1.0, np.abs(upper[up])),
        ]
    )


def process_cpu() -> float:
    """CPU of this process and of the children it waited for (a subprocess solver's), s. From
    getrusage, not time.process_time: once a process has a CPU timer armed (a worker's RLIMIT_CPU,
    judge/cpu_limit.py), Linux answers CLOCK_PROCESS_CPUTIME_ID from a sample updated every
    scheduler tick (steps of 3–4 ms measured), while getrusage stays exact."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


_cpu = process_cpu


def finer_grid(prepared: Prepared, first_dt: float | None) -> Prepared | None:
    """The instance on the fixed grid Δ = first_dt, when that is finer than its own (else None);
    prepared once per process."""
    grid = prepared.instance.grid
    if first_dt is None or grid is None or grid.dt <= first_dt * (1 + 1e-9):
        return None
    return prepared_for(dataclasses.replace(prepared.instance, grid=time_grid(first_dt)))


class Loop:
    """The exchange method for one solver, start and instance. With `first_dt` (finer than the
    starting grid), round 1 solves that fixed grid; its answer is round 2's start, and the scan of
    it seeds the working set (the later rounds are the starting grid plus the working set)."""

    def __init__(
        self,
        prepared: Prepared,
        solver: Solver,
        options: dict,
        limits: Limits,
        max_rounds: int,
        first_dt: float | None = FIRST_DT,
    ):
        self.prepared = prepared
        self.base = prepared.assembly
        self.solver = solver
        self.options = options
        self.limits = limits
        self.max_rounds = max_rounds
        self.first_dt = first_dt

    def _nlp(self, keys: list[RowKey], x0: np.ndarray, last: SolveResult | None = None):
        """The round's NLP from x0; the last round's multipliers carried over (its rows are a prefix
        of this round's; the new rows start at 0) for solvers that warm-start from them."""
        frozen = [(k.tau, k.sphere, k.object) for k in keys]
        problem = self.prepared.problem
        nlp = assemble(self.base, extras(self.prepared, keys), lambda: with_working_rows(problem, frozen))
        lam_g0 = lam_x0 = None
        lam_g, lam_x = (last.lam_g, last.lam_x) if last is not None else (None, None)
        if lam_g is not None and lam_x is not None and len(lam_x) == nlp.n:
            lam_g0 = np.zeros(nlp.m)
            lam_g0[: len(lam_g)] = lam_g[: nlp.m]
            lam_x0 = np.asarray(lam_x, dtype=float).copy()
        return dataclasses.replace(nlp, x0=np.asarray(x0, dtype=float).copy(), lam_g0=lam_g0, lam_x0=lam_x0)

    def _limits(self, round_no: int, began: float, retry: bool = False) -> Limits:
        """The round's limits: the CPU left of the job's (`began`: the loop's start on _cpu)."""
        log = self.limits.log_path
        if log is not None:
            tag = f"_round{round_no}" + ("_retry" if retry else "")
            log = Path(log).with_name(f"{Path(log).stem}{tag}{Path(log).suffix}")
        return Limits(time_s=max(self.limits.time_s - (_cpu() - began), 1e-3), log_path=log)

    def _solve_round(
        self, rounds: Rounds, nlp, round_no: int, began: float, retry: bool = False
    ) -> SolveResult:
        build0 = _cpu()
        self.solver.prepare(nlp)
        limits = self._limits(round_no, began, retry)
        self.solver.setup(nlp, self.options, limits)
        rounds.build_s += _cpu() - build0
        nlp.clock.reset()
        cpu0 = _cpu()
        try:
            result = self.solver.solve(nlp, self.options, limits)
        finally:
            rounds.cpu_s += _cpu() - cpu0
        spent = nlp.clock.spent(result.eval_s)
        if spent is not None:
            rounds.eval_s = (rounds.eval_s or 0.0) + spent
        if result.iterations is not None:
            rounds.iterations = (rounds.iterations or 0) + result.iterations
        for key, count in (result.evaluations or {}).items():
            rounds.evaluations[key] = rounds.evaluations.get(key, 0) + count
        return result

    def solve(self, start_free: np.ndarray) -> Rounds:
        wall0, began = time.perf_counter(), _cpu()
        build0 = _cpu()
        keys: list[RowKey] = []
        rounds = Rounds(None, None, keys, 0, 0, self.base.engine, build_s=_cpu() - build0)
        x0 = self._first_round(rounds, start_free, began)
        build0 = _cpu()
        nlp = self._nlp(keys, start_free if x0 is None else x0)
        rounds.rows_final, rounds.build_s = nlp.m, rounds.build_s + _cpu() - build0
        while True:
            rounds.rounds += 1
            result = self._solve_round(rounds, nlp, rounds.rounds, began)
            why = unusable(result, nlp)
            if why and rounds.rounds > 1 and result.claim != Claim.TIME_LIMIT:
                # once: the same rows from the job's own start, cold (a warm start can strand a solver)
                nlp = self._nlp(keys, start_free)
                result = self._solve_round(rounds, nlp, rounds.rounds, began, retry=True)
                why = unusable(result, nlp) and f"{why}, and again from the start"
            rounds.result = result
            if why:
                # the record keeps the last round that could be built on, with its own rows
                rounds.stop = f"round {rounds.rounds}: {why}"
                if rounds.x is None and result.x is not None and len(result.x) == nlp.n:
                    rounds.x, rounds.rows_final = np.asarray(result.x, dtype=float), nlp.m
                    rounds.solved_rows = len(keys)
                rounds.timed_out = result.claim == Claim.TIME_LIMIT
                break
            rounds.x, rounds.rows_final, rounds.solved_rows = (
                np.asarray(result.x, dtype=float),
                nlp.m,
                len(keys),
            )
            check0 = _cpu()
            added = self._exchange(rounds, keys)
            rounds.check_s += _cpu() - check0
            stop = self._stop(rounds, added, began)
            if stop is None or stop:
                rounds.stop = stop or ""
                break
            keys.extend(added)
            build0 = _cpu()
            assert rounds.x is not None  # a usable round has a point
            nlp = self._nlp(keys, rounds.x, result)
            rounds.build_s += _cpu() - build0
        rounds.wall_s = time.perf_counter() - wall0
        return rounds

    def _first_round(self, rounds: Rounds, start_free: np.ndarray, began: float) -> np.ndarray | None:
        """Round 1 on the finer fixed grid (none: None): its point, with the working set seeded
        (rounds.keys) by the rows its scan finds violated or nearly active. None when it has no
        usable point: round 2 then starts from the job's start with no rows, as without it. A
        one-round limit solves the starting grid alone."""
        build0 = _cpu()
        finer = finer_grid(self.prepared, self.first_dt) if self.max_rounds > 1 else None
        if finer is None:
            return None
        nlp = dataclasses.replace(finer.nlp, x0=np.asarray(start_free, dtype=float).copy())
        rounds.build_s += _cpu() - build0
        rounds.rounds += 1
        result = self._solve_round(rounds, nlp, rounds.rounds, began)
        if unusable(result, nlp):
            return None
        x = np.asarray(result.x, dtype=float)
        check0 = _cpu()
        rounds.x = x  # scanned on the starting grid's rows, as every round's point
        rounds.keys.extend(self._exchange(rounds, []))
        rounds.x, rounds.clean = None, False  # its rows are not the later rounds' rows
        rounds.check_s += _cpu() - check0
        return x

    def _stop(self, rounds: Rounds, added: list[RowKey], began: float) -> str | None:
        """None: the scan is clean; "": go on; else why the loop ends unproven."""
        if rounds.clean:
            return None
        if not added:
            return f"round {rounds.rounds} found no row to add, yet the scan finds a row violated"
        if rounds.rounds >= self.max_rounds:
            return f"not done after {rounds.rounds} rounds (the round limit)"
        if _cpu() - began >= self.limits.time_s:
            rounds.timed_out = True
            return f"the time limit ran out after {rounds.rounds} rounds"
        return ""

    def _exchange(self, rounds: Rounds, keys: list[RowKey]) -> list[RowKey]:
        """The rows the next round needs; rounds.clean when the scan finds no row violated (then
        the loop ends: the proof is the judgement's certificate, judge/independent.py, which
        would only repeat one computed here)."""
        assert rounds.x is not None
        instance = self.prepared.instance
        evaluate: Evaluate = grid_rows(self.base, full_x(instance, rounds.x))
        taus = scan_taus(keys, self.base.taus)
        sampled = evaluate(taus)  # once: the minima and the holes read the same samples
        found = local_minima(instance, evaluate, taus, 1.0 + NEAR_MARGIN, NEAR_SLACK_RAD, sampled)
        rounds.clean = not _violated(found)
        if rounds.clean:
            return []
        added = new_rows(found, keys)
        return added + fill_holes(instance, sampled[0], taus, found, [*keys, *added])
