"""The motion table: how human-like each Pb motion is (docs/motion.md), one row per Pb record that
holds a point (repeat 0 only: a repeat re-times the same solve).

Columns: problem, Δ and grid, solver, start (with "pk" for a perturbed copy k of start 0), status,
collision-free on the dense check, straightness (path length / distance), τ of the speed peak,
speed skew, jerk cost in m²/s⁵ (the record keeps mm²/s⁵; 1 m² = 10⁶ mm²) and the largest joint
excursion in degrees with its joint, over the revolute joints (a sliding joint's excursion is in mm:
the Panda's fingers, issue 26). CSV keeps the record's units and every joint's excursion (rad, mm for
a sliding joint; ARoS's 11 columns, more for a robot with more joints). The
note under the table gives the minimum-jerk reference values and what human reaching looks like.
`MOTION`, a spec of report/spec.py, writes it.
"""

from __future__ import annotations

import math
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING

from ..judge.record_view import Records, RecordView, grid_label
from ..models.motion_metrics import MM2_PER_M2, minimum_jerk_note
from ..store.records import number_or_none
from .cells import distinguish_scenes, solver_order
from .format import EMPTY, fixed, latex_text, missing, yes_no
from .pairs import instance_sort_key
from .spec import Block, RecordTable

if TYPE_CHECKING:  # pandas loads when the table is built, not with the registry of tables
    import pandas as pd

N_JOINTS = 11  # ARoS's: the CSV's excursion columns at least
METRICS = ("straightness", "speed_peak_tau", "speed_skew", "jerk_cost")
COLUMNS = (
    "Problem",
    "Grid",
    "Solver",
    "Start",
    "Status",
    "Collision-free",
    "Straightness",
    "Peak τ",
    "Skew",
    "Jerk (m²/s⁵)",
    "Largest excursion",
)
CSV_COLUMNS = (
    "problem",
    "dt",
    "N_T",
    "grid",
    "solver",
    "start",
    "perturbation",
    "status",
    "collision_free",
    *METRICS,
    "excursion_max_deg",
    "excursion_joint",
)


def excursion_columns(count: int) -> tuple[str, ...]:
    return tuple(f"joint_excursion_rad{k}" for k in range(1, max(count, N_JOINTS) + 1))


NOTES = (
    "Straightness - hand-path length over the straight-line distance ‖H(1) − H(0)‖ (1 = straight); "
    "Peak τ - when the hand is fastest (fraction of T); Skew - skewness of the hand-speed profile "
    "read as a distribution over τ (> 0: early peak and a long deceleration, < 0: late peak); "
    "Jerk - ∫‖d³H/dt³‖² dt with T = 1 s; Largest excursion - max − min over the motion of the joint "
    "that moves most. Repeat 0 only; "
    f"{EMPTY} not recorded (a record written before the metrics existed)."
)


@cache
def sliding_joints(robot: str | None, scene_dir: str | None) -> frozenset[int] | None:
    """The posture entries (0-based) of a robot's sliding joints, whose excursion is in mm (a record
    before schema 9 is ARoS's, which has none); None when its robot file is not found, so that mm
    are never ranked as rad."""
    if robot is None:
        return frozenset()
    from ..errors import UserError
    from ..robot.robot_file import load_robot, robot_file

    try:
        loaded = load_robot(robot_file(robot, Path(scene_dir) if scene_dir else None))
    except (UserError, OSError, ValueError):
        return None
    return frozenset(int(k) for k in loaded.prismatic.nonzero()[0])


def _largest(
    excursion: list | None, sliding: frozenset[int] | None = frozenset()
) -> tuple[float | None, int | None]:
    """(degrees, joint number 1…n) of the largest excursion of a revolute joint."""
    if sliding is None:
        return None, None
    values = [number_or_none(v) for v in excursion or []]
    known = [(v, k + 1) for k, v in enumerate(values) if v is not None and k not in sliding]
    if not known:
        return None, None
    value, joint = max(known)
    return math.degrees(value), joint


def rows(records: Records) -> pd.DataFrame:
    """One row per Pb record with a point (repeat 0), in the record's units; a problem name that
    two scene files share is told apart by its scene, as in the other tables."""
    chosen = [
        r
        for r in distinguish_scenes(records)
        if r.part == "b"
        and r.get("x") is not None
        and r.repeat == 0
        and r.unperturbed  # the copies feed the stability statistic only
    ]
    rank = {s: i for i, s in enumerate(solver_order(r.solver for r in chosen))}
    chosen.sort(key=lambda r: (instance_sort_key(r.instance), rank[r.solver], r.start))
    found = []
    spans_of = [r.get("joint_excursion_rad") for r in chosen]
    columns = excursion_columns(max((len(v) for v in spans_of if isinstance(v, list)), default=0))
    for r, excursion in zip(chosen, spans_of, strict=True):
        scene_dir = str(Path(r.scene_file).parent) if r.scene_file else None
        degrees, joint = _largest(excursion, sliding_joints(r.get("robot"), scene_dir))
        spans = list(excursion) if isinstance(excursion, list) else []
        found.append(
            {
                "problem": r.problem,
                "dt": r.get("dt"),
                "N_T": r.n_steps,
                "grid": r.grid,
                "solver": r.solver,
                "start": r.start,
                "perturbation": r.perturbation,
                "status": r.status,
                "collision_free": r.collision_free,
                **{k: number_or_none(r.get(k)) for k in METRICS},
                "excursion_max_deg": degrees,
                "excursion_joint": joint,
                **{
                    name: number_or_none(spans[k]) if k < len(spans) else None
                    for k, name in enumerate(columns)
                },
            }
        )
    import pandas as pd

    return pd.DataFrame(found, columns=[*CSV_COLUMNS, *columns])


def _texts(row: pd.Series) -> list[str]:
    grid = grid_label(float(row["dt"]), str(row["grid"]))  # every Pb record has its Δ
    start = str(int(row["start"])) if not missing(row["start"]) else ""
    if not missing(row["perturbation"]):
        start += f"p{int(row['perturbation'])}"
    free = yes_no(row["collision_free"])
    jerk = None if missing(row["jerk_cost"]) else row["jerk_cost"] / MM2_PER_M2
    largest = EMPTY
    if not missing(row["excursion_max_deg"]):
        largest = f"{row['excursion_max_deg']:.1f}° (θ{int(row['excursion_joint'])})"
    return [
        str(row["problem"]),
        grid,
        str(row["solver"]),
        start or EMPTY,
        str(row["status"]),
        free,
        fixed(row["straightness"], 3),
        fixed(row["speed_peak_tau"], 3),
        fixed(row["speed_skew"], 3),
        fixed(jerk, 1),
        largest,
    ]


CAPTION = "Motion metrics of the Pb solutions: how human-like each reach is"


class MotionTableSpec(RecordTable["pd.DataFrame"]):
    """The model is `rows(records)`."""

    key = "motion"
    name = "Motion table"
    label = "tab:aros-motion"
    columns = COLUMNS
    tabular = "llllllrrrrr"
    empty = "No Pb records with a point."
    empty_in_latex = True
    starts_refusal = "has every start already"

    def build(self, records: list[RecordView], starts: str) -> pd.DataFrame:
        return rows(records)

    def frame(self, model: pd.DataFrame) -> pd.DataFrame:
        return model

    def caption(self, model: pd.DataFrame) -> str:
        return CAPTION

    def title(self, model: pd.DataFrame) -> str:
        return f"**{self.name}.** {CAPTION} (docs/motion.md)."

    def notes(self, model: pd.DataFrame) -> list[str]:
        return [NOTES, minimum_jerk_note()]

    def blocks(self, model: pd.DataFrame) -> list[Block]:
        return [Block(None, [_texts(row) for _, row in model.iterrows()])]

    def tex(self, text: str) -> str:
        """LaTeX, with the jerk's derivative as mathematics."""
        return latex_text(text.replace("d³H/dt³", "d^3H/dt^3")).replace(
            r"d\textasciicircum{}3H/dt\textasciicircum{}3", r"$d^3H/dt^3$"
        )

    def latex_cells(self, texts: list[str]) -> list[str]:
        """A negative number's minus sign in mathematics."""
        return [f"$-${self.tex(text[1:])}" if text[:1] == "-" else self.tex(text) for text in texts]


MOTION = MotionTableSpec()


def render_motion_table(records: Records, fmt: str) -> str:
    """The motion table as markdown, csv or latex."""
    return MOTION.render(fmt, rows(records))
