"""Does a solver ranking carry over from one robot to another? (`aros-bench table RUN… --table
robots`, issue 26).

From the records of two or more robots (a record without `robot` is ARoS's, before schema 9), read
from one run or several (`table A B`):
- **Matched.** Only what every robot has: the instance kinds (part, Δ, grid), the starts (0 … K−1)
  and the solvers that each robot has a record of that is not absent (not installed, skipped); the
  perturbed copies of start 0 stay. The rest is left out and named in the notes, so that no robot
  is ranked on instances, starts or rivals the other has not met. The notes also give each robot's
  time limits and copies per verdict, which the matching cannot equalise.
- Records of one robot, or of robots with no instance kind, start or solver in common, are refused
  (UserError): there is nothing to set side by side.
- **Per robot**, over its matched records: the shifted geometric mean of CPU time of report/sgm.py
  (its common set, its shift, a failure charged at the pair's time limit), the solver's rank by it
  (1 = fastest; ties share the lower rank) and how many of its pairs it solved (judge/record_view.py
  SOLVED_RULE).
- **Agreement**: Kendall's τ-b (scipy.stats.kendalltau) between the first robot's SGM order and each
  other's, over the solvers both rank; 1 = the same order, −1 = reversed.
- **Coin-flips**: per robot, the share of its verdicts with perturbed copies that are coin-flips
  (report/stats.py: fewer than 7/8 of the copies agree with start 0); none without perturbed copies.
- **Certified motions**: per robot, the motion metrics (docs/motion.md) of its matched records that
  are optimal and certified collision-free in continuous time (repeat 0, unperturbed), as the
  median over instances of each instance's median: solvers that land on the same motion count once
  per instance, not once each.
The first robot is ARoS when it is among them, the others follow in name order.
"""

from __future__ import annotations

import statistics
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

from ..errors import UserError
from ..judge.record_view import ABSENT, RecordView
from .cells import highest_jobs, solver_order
from .format import EMPTY, fixed
from .sgm import SgmRow, SgmTable, sgm_table
from .spec import Block, RecordTable, TableSpec

if TYPE_CHECKING:
    import pandas as pd

FIRST_ROBOT = "aros"  # ARoS's records are the reference the others are set beside (RecordView.robot_name)
CSV_COLUMNS = ("robot", "solver", "sgm_s", "rank", "solved", "pairs_run", "solved_common", "common")
Kind = tuple[str, float | None, str]  # (part, Δ or None, grid)
MOTION_METRICS = ("straightness", "speed_peak_tau", "speed_skew")


def by_robot(records: list[RecordView]) -> dict[str, list[RecordView]]:
    """The records of each robot, ARoS's first, the others in name order."""
    groups: dict[str, list[RecordView]] = {}
    for record in records:
        groups.setdefault(record.robot_name, []).append(record)
    return {name: groups[name] for name in sorted(groups, key=lambda name: (name != FIRST_ROBOT, name))}


def kind_of(record: RecordView) -> Kind:
    _, dt, grid = record.instance
    return (record.part, dt, grid)


def kind_label(kind: Kind) -> str:
    part, dt, grid = kind
    if dt is None:
        return f"P{part}"
    return f"P{part} Δ={dt:g}" if grid == "fixed" else f"P{part} {grid} from Δ={dt:g}"


def ranks(rows: list[SgmRow]) -> dict[str, int]:
    """1 = the lowest SGM; solvers with equal SGM share the lower rank; no SGM, no rank."""
    timed = sorted((row.sgm_s, row.solver) for row in rows if row.sgm_s is not None)
    out: dict[str, int] = {}
    for position, (value, solver) in enumerate(timed, start=1):
        tied = [out[s] for v, s in timed[: position - 1] if v == value]
        out[solver] = tied[0] if tied else position
    return out


def kendall_tau(first: dict[str, int], other: dict[str, int]) -> tuple[float | None, int]:
    """(τ-b of the two rank orders over the solvers both rank, how many); None below 3 solvers or
    when either order is all ties."""
    both = [s for s in first if s in other]
    if len(both) < 3:
        return None, len(both)
    from scipy.stats import kendalltau

    tau = kendalltau([first[s] for s in both], [other[s] for s in both]).statistic
    return (None if tau != tau else float(tau)), len(both)


@dataclass(frozen=True)
class RobotsModel:
    """The matched records of each robot, and what was left out to match them."""

    robots: tuple[str, ...]
    matched: dict[str, list[RecordView]]
    kinds: tuple[Kind, ...]
    solvers: tuple[str, ...]
    left_kinds: tuple[tuple[str, Kind], ...]  # (robot, kind) another robot has no record of
    left_solvers: tuple[tuple[str, str], ...]  # (robot, solver) absent on another robot
    left_starts: tuple[tuple[str, int], ...]  # (robot, start) another robot has no record of
    absent_everywhere: tuple[str, ...]  # solvers with records on no robot but absent ones
    jobs: int

    @cached_property
    def sgm(self) -> dict[str, SgmTable]:
        return {robot: sgm_table(self.matched[robot]) for robot in self.robots}  # type: ignore[arg-type]

    @cached_property
    def ranks(self) -> dict[str, dict[str, int]]:
        return {robot: ranks(self.sgm[robot].rows) for robot in self.robots}

    @cached_property
    def coin_flips(self) -> dict[str, tuple[int, int]]:
        """{robot: (coin-flip verdicts, verdicts with perturbed copies)}."""
        from .stats import COIN_FLIP, STABLE, stats_rows

        out = {}
        for robot in self.robots:
            if all(r.unperturbed for r in self.matched[robot]):
                out[robot] = (0, 0)
                continue
            verdicts = stats_rows(self.matched[robot])["verdict"]
            out[robot] = (int((verdicts == COIN_FLIP).sum()), int(verdicts.isin([STABLE, COIN_FLIP]).sum()))
        return out

    @cached_property
    def motions(self) -> dict[str, tuple[int, int, dict[str, float]]]:
        """{robot: (certified motions, instances, {metric: median over instances of each instance's
        median})}, for the robots that have any."""
        out = {}
        for robot in self.robots:
            per_instance: dict[tuple, list[RecordView]] = {}
            for r in self.matched[robot]:
                if r.solved and r.get("certified") is True and r.repeat == 0 and r.unperturbed:
                    per_instance.setdefault(r.instance, []).append(r)
            medians: dict[str, list[float]] = {k: [] for k in MOTION_METRICS}
            for chosen in per_instance.values():
                for k in MOTION_METRICS:
                    values = [float(v) for r in chosen if (v := r.get(k)) is not None]
                    if values:
                        medians[k].append(statistics.median(values))
            if per_instance and all(medians.values()):
                count = sum(len(chosen) for chosen in per_instance.values())
                out[robot] = (count, len(per_instance), {k: statistics.median(v) for k, v in medians.items()})
        return out

    def limits(self, robot: str) -> str:
        """The time limits its matched records ran under (s), as text."""
        found = sorted({r.time_limit_s for r in self.matched[robot] if r.time_limit_s is not None})
        return (", ".join(f"{t:g}" for t in found) + " s") if found else "not recorded"

    def copies(self, robot: str) -> int:
        """The most perturbed copies of start 0 any of its verdicts has."""
        counts: dict[tuple, set] = {}
        for r in self.matched[robot]:
            if not r.unperturbed:
                counts.setdefault((r.instance, r.solver), set()).add(r.perturbation)
        return max((len(c) for c in counts.values()), default=0)

    def row(self, robot: str, solver: str) -> SgmRow | None:
        return next((row for row in self.sgm[robot].rows if row.solver == solver), None)


def robots_model(records: list[RecordView]) -> RobotsModel:
    groups = by_robot(records)
    robots = tuple(groups)
    if len(robots) < 2:
        raise UserError(
            f"--table robots sets robots side by side; these records are {', '.join(robots) or 'none'}'s "
            "alone: give the run directories of two robots"
        )
    run = {robot: [r for r in mine if r.kind != ABSENT] for robot, mine in groups.items()}
    kinds_of = {robot: {kind_of(r) for r in mine} for robot, mine in run.items()}
    starts_of = {robot: {r.start for r in mine} for robot, mine in run.items()}
    present = {robot: {r.solver for r in mine} for robot, mine in run.items()}
    kinds = set.intersection(*kinds_of.values())
    starts = set.intersection(*starts_of.values())
    solvers = set.intersection(*present.values())
    if not (kinds and starts and solvers):
        have = "; ".join(
            f"{robot}: {', '.join(sorted(map(kind_label, kinds_of[robot])))}" for robot in robots
        )
        raise UserError(
            f"--table robots: the robots have no instance kind, start and solver in common ({have})"
        )
    matched = {
        robot: [r for r in mine if kind_of(r) in kinds and r.solver in solvers and r.start in starts]
        for robot, mine in groups.items()
    }
    order = sorted(kinds, key=lambda k: (k[0], k[2] != "fixed", -(k[1] or 0.0)))
    left_kinds = tuple(sorted((robot, k) for robot in robots for k in kinds_of[robot] - kinds))
    every = {r.solver for r in records}
    left_solvers = tuple(
        sorted((robot, s) for robot in robots for s in every - solvers if s in present[robot])
    )
    left_starts = tuple(sorted((robot, k) for robot in robots for k in starts_of[robot] - starts))
    nowhere = tuple(solver_order(every - {s for mine in present.values() for s in mine}))
    return RobotsModel(
        robots,
        matched,
        tuple(order),
        tuple(solver_order(solvers)),
        left_kinds,
        left_solvers,
        left_starts,
        nowhere,
        highest_jobs(records),
    )


class _SideBySide(TableSpec[RobotsModel]):
    """The printed grid: its header depends on the robots, so it is made per model."""

    tabular_per_robot = "rrr"

    def __init__(self, spec: RobotsSpec, model: RobotsModel) -> None:
        self.spec = spec
        self.name = spec.name
        self.label = spec.label
        self.columns = (
            "Solver",
            *(f"{robot} {what}" for robot in model.robots for what in ("SGM CPU (s)", "rank", "solved")),
        )
        self.tabular = "l" + self.tabular_per_robot * len(model.robots)

    def caption(self, model: RobotsModel) -> str:
        return self.spec.caption(model)

    def notes(self, model: RobotsModel) -> list[str]:
        return self.spec.notes(model)

    def blocks(self, model: RobotsModel) -> list[Block]:
        return self.spec.blocks(model)


class RobotsSpec(RecordTable[RobotsModel]):
    key = "robots"
    name = "Robots"
    label = "tab:aros-robots"
    starts_refusal = "sets every start of each robot side by side already"

    def build(self, records: list[RecordView], starts: str) -> RobotsModel:
        return robots_model(records)

    def caption(self, model: RobotsModel) -> str:
        kinds = ", ".join(kind_label(k) for k in model.kinds) or "none"
        return (
            f"The solvers' ranking on {', '.join(model.robots)}: the shifted geometric mean of CPU time, "
            f"its rank and the pairs solved, per robot, over what every robot has (instances: {kinds})"
        )

    def blocks(self, model: RobotsModel) -> list[Block]:
        rows = []
        for solver in model.solvers:
            texts = [solver]
            for robot in model.robots:
                row = model.row(robot, solver)
                rank = model.ranks[robot].get(solver)
                texts += [
                    fixed(row.sgm_s, 3) if row else EMPTY,
                    str(rank) if rank is not None else EMPTY,
                    f"{row.solved}/{row.pairs_run}" if row else EMPTY,
                ]
            rows.append(texts)
        return [Block(None, rows)]

    def notes(self, model: RobotsModel) -> list[str]:
        first = model.robots[0]
        lines = []
        for robot in model.robots:
            table = model.sgm[robot]
            flips, verdicts = model.coin_flips[robot]
            flip_text = (
                f"{flips} of {verdicts} verdicts with perturbed copies are coin-flips "
                f"({flips / verdicts:.0%})"
                if verdicts
                else "no perturbed copies, so no coin-flip rate"
            )
            copies = model.copies(robot)
            lines.append(
                f"{robot}: {len(model.matched[robot])} records, {len(table.common)} common (instance, "
                f"start) pairs of {len(table.pairs)}, time limits {model.limits(robot)}; {flip_text}"
                + (f" (up to {copies} perturbed copies per verdict)." if copies else ".")
            )
        for robot in model.robots[1:]:
            tau, count = kendall_tau(model.ranks[first], model.ranks[robot])
            said = "undefined" if tau is None else f"{tau:+.2f}"
            lines.append(
                f"Kendall's τ-b of the SGM orders, {first} against {robot}: {said} over {count} solvers."
            )
        for robot, (count, instances, median) in model.motions.items():
            lines.append(
                f"{robot}'s {count} certified motions on {instances} instances, the median over instances "
                f"of each one's median: straightness {median['straightness']:.3f}, speed peak at "
                f"τ = {median['speed_peak_tau']:.3f}, skew {median['speed_skew']:+.3f} (a minimum-jerk "
                "reach: 1, 0.5, 0; human reaching peaks at about a third, docs/motion.md)."
            )
        if model.left_kinds:
            left = "; ".join(f"{robot} {kind_label(k)}" for robot, k in model.left_kinds)
            lines.append(f"Left out, as not every robot has them: {left}.")
        if model.left_starts:
            left = "; ".join(f"{robot} {k}" for robot, k in model.left_starts)
            lines.append(f"Starts left out, as not every robot has them: {left}.")
        if model.left_solvers:
            left = "; ".join(f"{robot} {s}" for robot, s in model.left_solvers)
            lines.append(f"Solvers left out, absent on another robot: {left}.")
        if model.absent_everywhere:
            lines.append(f"Not available on any robot: {', '.join(model.absent_everywhere)}.")
        lines.append(
            "SGM as in the SGM table (report/sgm.py: s = 0.1 s, over each robot's common set, a failure "
            "charged at the pair's time limit); rank 1 = fastest; solved = pairs solved of pairs run "
            "(optimal and, for Pb, collision-free). A coin-flip: fewer than 7/8 of the perturbed copies "
            "of start 0 share its verdict."
        )
        if model.jobs > 1:
            lines.append(f"Timings under -j N > 1 are not comparable (these records: -j {model.jobs}).")
        return lines

    def frame(self, model: RobotsModel) -> pd.DataFrame:
        import pandas as pd

        rows = [
            {
                "robot": robot,
                "solver": row.solver,
                "sgm_s": row.sgm_s,
                "rank": model.ranks[robot].get(row.solver),
                "solved": row.solved,
                "pairs_run": row.pairs_run,
                "solved_common": row.solved_common,
                "common": row.common,
            }
            for robot in model.robots
            for row in model.sgm[robot].rows
        ]
        return pd.DataFrame(rows, columns=list(CSV_COLUMNS)).astype({"rank": "Int64"})

    def markdown(self, model: RobotsModel) -> str:
        return _SideBySide(self, model).markdown(model)

    def latex(self, model: RobotsModel) -> str:
        return _SideBySide(self, model).latex(model)


ROBOTS = RobotsSpec()
