"""Figures of one Pb motion θ(τ): the scene in 3-D, the joint angles and the hand's speed.

The numbers come from report/motion.py (numpy kinematics and the dense check, never the compiled NLP).

- `scene_figure`: one figure, two 3-D views of the same scene, orthographic, equal aspect ratio (one mm
  is as long along X, Y and Z), axes in mm (world frame): the whole motion from one side, and a
  close-up of the target and obstacles from the other side (lines and spheres clipped to its box).
  Target and obstacles are translucent ellipsoid surfaces (target orange, obstacles grey); the arm's
  links (shoulder – elbow – wrist – hand, thick, joints as dots; each finger hand – knuckle – distal –
  tip, thinner) at τ = 0, ¼, ½, ¾, 1 coloured by τ (viridis); the 21 body spheres, translucent, and the
  links dashed, at one instant: the dense check's closest approach; the hand path H(τ) and H at the
  grid points τ_i where Pb's rows are imposed; and, when the dense check finds a collision, the path
  in red while some sphere is inside some object and the worst sphere at its worst instant in red
  with a ×. One legend below both views.
- `joints_figure`: θ1…θ7 (arm) and θ9…θ11 (fingers; θ8, the spread, only when it is not 0) in degrees
  over τ, t_b and any collision interval marked.
- `speed_figure`: |dH/dt| in mm/s with T = 1 s over τ (central differences of H(τ)), the direct
  movement alone (θb = θ0: every joint on the minimum-jerk profile of eq. 1, whose hand speed is
  bell-shaped when the hand path is nearly straight — P1/P2 — and two-peaked when the hand turns over
  for an above grip — P3/P4) dashed for comparison, the grid points and any collision interval marked,
  the speed peak and the motion metrics of docs/motion.md beside their minimum-jerk values.

Each figure is saved as PNG (150 dpi) and PDF (report/figure_files.py); the functions return the
paths written. Figures are matplotlib `Figure` objects, never pyplot's: files, never windows, and no
global backend switch.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.ticker import MaxNLocator

from ..problem.instance import Instance
from ..problem.motion import BOUNCE_TIME, DURATION_S
from ..problem.scene import SceneObject
from ..robot.kinematics import Posture
from .figure_files import save
from .margins_plot import margins_figure
from .motion import Motion, check_instance, dense_summary, intervals, mark_metrics, motion, postures, title

INSTANTS = (0.0, 0.25, 0.5, 0.75, 1.0)  # postures drawn in the scene
# (title, elevation, azimuth, close-up?): the whole motion, and the objects seen from the other side
VIEWS = (
    ("whole motion", 22.0, -125.0, False),
    ("close-up of the target and obstacles", 38.0, -35.0, True),
)
CLOSE_UP_PAD_MM = 110.0
TARGET_COLOUR = "#f28e2b"
OBSTACLE_COLOUR = "#7f7f7f"
COLLISION_COLOUR = "#d62728"
PATH_COLOUR = "black"
HAND_JOINTS = range(7, 11)  # a Barrett hand's, on ARoS
HAND_NAMES = {7: "θ8 spread", 8: "θ9 finger 1", 9: "θ10 finger 2", 10: "θ11 finger 3"}


# ------------------------------------------------------------------------------------------- scene


def ellipsoid_mesh(
    centre, rotation: np.ndarray, half_size, n_u: int = 28, n_v: int = 16
) -> tuple[np.ndarray, ...]:
    """X, Y, Z of an ellipsoid's surface: c + R diag(s) (unit sphere)."""
    u = np.linspace(0.0, 2 * np.pi, n_u)
    v = np.linspace(0.0, np.pi, n_v)
    unit = np.stack(
        [np.outer(np.cos(u), np.sin(v)), np.outer(np.sin(u), np.sin(v)), np.outer(np.ones_like(u), np.cos(v))]
    )
    local = unit * np.asarray(half_size, dtype=float)[:, None, None]
    world = np.einsum("ij,jab->iab", np.asarray(rotation, dtype=float), local)
    return tuple(world[i] + float(centre[i]) for i in range(3))


def _object_surface(ax, obj: SceneObject, colour: str, alpha: float) -> None:
    x, y, z = ellipsoid_mesh(obj.position_mm, obj.rotation, obj.half_size_mm)
    ax.plot_surface(x, y, z, color=colour, alpha=alpha, linewidth=0, shade=True)


def _sphere_surface(ax, centre, radius: float, colour: str, alpha: float, clip: dict | None = None) -> None:
    x, y, z = ellipsoid_mesh(centre, np.eye(3), (radius, radius, radius), n_u=14, n_v=9)
    ax.plot_surface(x, y, z, color=colour, alpha=alpha, linewidth=0, shade=False, **(clip or {}))


def _coords(point, count: int) -> np.ndarray:
    """A point of a posture of arrays (some coordinates may be plain numbers) as 3 × count."""
    return np.array([np.broadcast_to(np.asarray(c, dtype=float), (count,)) for c in point])


@dataclass(frozen=True)
class Snapshot:
    """What the scene draws of one posture: the arm chain, the fingers, the spheres."""

    chain: np.ndarray  # 3 × 4: shoulder, elbow, wrist, hand
    fingers: tuple[np.ndarray, ...]  # per finger: hand, then its points (Barrett: knuckle, distal, tip)
    spheres: tuple[tuple[np.ndarray, float], ...]


def snapshots(body: Posture, count: int) -> list[Snapshot]:
    """Split a posture evaluated at `count` instants into one Snapshot per instant."""
    chain = np.stack([_coords(body.point(n), count) for n in ("shoulder", "elbow", "wrist", "hand")], axis=1)
    fingers = [
        np.stack(
            [_coords(body.point("hand"), count)] + [_coords(point, count) for point in f.values()],
            axis=1,
        )
        for f in body.fingers
    ]
    spheres = [(_coords(c, count), r) for c, r in body.spheres]
    return [
        Snapshot(
            chain=chain[:, :, k],
            fingers=tuple(f[:, :, k] for f in fingers),
            spheres=tuple((c[:, k], r) for c, r in spheres),
        )
        for k in range(count)
    ]


def _draw_arm(
    ax, shot: Snapshot, colour, width: float = 4.0, zorder: int = 5, clip: dict | None = None
) -> None:
    """Thick links shoulder – elbow – wrist – hand (joints as dots, except in a clipped close-up,
    where a dot would outlive its clipped links), thinner fingers."""
    clip = clip or {}
    ax.plot(*shot.chain, color=colour, lw=width, solid_capstyle="round", zorder=zorder, **clip)
    if not clip.get("axlim_clip"):
        ax.scatter(*shot.chain[:, :3], color=colour, s=22, depthshade=False, zorder=zorder + 1)
    for finger in shot.fingers:
        ax.plot(*finger, color=colour, lw=width * 0.5, solid_capstyle="round", zorder=zorder, **clip)


def _limits(points: np.ndarray, pad: float = 60.0) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper corners of a box around the points; the axes get a box aspect equal to its
    sides, so one mm is as long along X, Y and Z (equal aspect ratio, no empty cube)."""
    low, high = points.min(axis=1) - pad, points.max(axis=1) + pad
    short = (high - low).max() / 4  # no side shorter than a quarter of the longest
    grow = np.maximum(short - (high - low), 0.0) / 2
    return low - grow, high + grow


def scene_figure(
    instance: Instance, theta_b: np.ndarray, label: str, stem: Path, data: Motion | None = None
) -> list[Path]:
    """The scene from two viewpoints (see the module docstring); returns [png, pdf]."""
    theta_b = check_instance(instance, theta_b)
    data = data or motion(instance, theta_b)
    scene = instance.scene
    instants = np.array(INSTANTS)
    shots = snapshots(postures(instance, instants, theta_b)[1], instants.size)
    worst_tau = float((data.dense.where or {}).get("tau", BOUNCE_TIME))
    worst = snapshots(postures(instance, np.array([worst_tau]), theta_b)[1], 1)[0]
    colours = matplotlib.colormaps["viridis"](np.linspace(0.0, 0.85, instants.size))
    collides = bool(data.clash.any()) or not data.dense.collision_free

    # what must be in view: the objects, every drawn posture, the path; the close-up: the objects
    objects = [
        np.array(ellipsoid_mesh(obj.position_mm, obj.rotation, obj.half_size_mm)).reshape(3, -1)
        for obj in (*scene.obstacles, scene.target)
    ]
    whole = [
        data.hand,
        *objects,
        *(shot.chain for shot in shots),
        *(f for shot in shots for f in shot.fingers),
    ]
    boxes = {
        False: _limits(np.concatenate(whole, axis=1)),
        True: _limits(np.concatenate(objects, axis=1), CLOSE_UP_PAD_MM),
    }

    fig = Figure(figsize=(13.0, 7.4))
    sphere_colour = COLLISION_COLOUR if collides else "#4e79a7"
    for v, (view, elevation, azimuth, close) in enumerate(VIEWS):
        ax = fig.add_subplot(1, 2, v + 1, projection="3d", computed_zorder=False)
        ax.set_proj_type("ortho")
        clip = {"axlim_clip": close}
        for obj in scene.obstacles:
            _object_surface(ax, obj, OBSTACLE_COLOUR, 0.30)
        _object_surface(ax, scene.target, TARGET_COLOUR, 0.55)
        for centre, radius in worst.spheres:
            _sphere_surface(ax, centre, radius, sphere_colour, 0.10 if not close else 0.16, clip)
        for shot, colour in zip(shots, colours, strict=True):
            _draw_arm(ax, shot, colour, clip=clip)
        ax.plot(*worst.chain, color=sphere_colour, lw=1.5, ls="--", zorder=6, **clip)
        for finger in worst.fingers:
            ax.plot(*finger, color=sphere_colour, lw=1.0, ls="--", zorder=6, **clip)
        ax.plot(*data.hand, color=PATH_COLOUR, lw=1.4, zorder=7, **clip)
        dots = 9.0 if instance.bounce_grid.n_steps <= 20 else 4.0
        ax.scatter(*data.grid_hand, color=PATH_COLOUR, s=dots, depthshade=False, zorder=8, **clip)
        if collides:
            red = np.where(data.clash, data.hand, np.nan)
            ax.plot(*red, color=COLLISION_COLOUR, lw=3.0, zorder=9, **clip)
            centre, radius = worst.spheres[int(data.dense.where["sphere"]) - 1]
            _sphere_surface(ax, centre, radius, COLLISION_COLOUR, 0.55, clip)
            ax.scatter(
                *centre[:, None],
                color=COLLISION_COLOUR,
                marker="X",
                s=130,
                edgecolors="white",
                linewidths=1.0,
                depthshade=False,
                zorder=10,
                **clip,
            )
        low, high = boxes[close]
        ax.set_xlim(low[0], high[0])
        ax.set_ylim(low[1], high[1])
        ax.set_zlim(low[2], high[2])
        ax.set_box_aspect(tuple(high - low), zoom=0.88)
        ax.view_init(elev=elevation, azim=azimuth)
        ax.set_xlabel("X (mm)", labelpad=8)
        ax.set_ylabel("Y (mm)", labelpad=8)
        ax.set_zlabel("Z (mm)", labelpad=8)
        ax.tick_params(labelsize=7)
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10]))
        ax.set_title(view, fontsize=10)

    lines = [
        Line2D([], [], color=c, lw=4, label=f"arm and fingers at τ = {t:g}")
        for t, c in zip(instants, colours, strict=True)
    ]
    obstacle_names = ", ".join(o.name for o in scene.obstacles)
    handles: list[Artist] = [*lines]
    handles += [
        Patch(color=TARGET_COLOUR, alpha=0.55, label=f"target ({scene.target.name})"),
        Patch(color=OBSTACLE_COLOUR, alpha=0.35, label=f"obstacles ({obstacle_names})"),
        Patch(
            color=sphere_colour,
            alpha=0.25,
            label=f"{scene.robot.n_spheres} body spheres at τ = {worst_tau:.3f} (closest approach)",
        ),
        Line2D([], [], color=sphere_colour, lw=1.5, ls="--", label=f"links at τ = {worst_tau:.3f}"),
        Line2D([], [], color=PATH_COLOUR, lw=1.4, label="hand path H(τ)"),
        Line2D(
            [],
            [],
            color=PATH_COLOUR,
            ls="",
            marker="o",
            ms=3.5,
            label=f"H at the grid points τ_i (N_T = {instance.bounce_grid.n_steps})",
        ),
    ]
    if collides:
        handles += [
            Line2D([], [], color=COLLISION_COLOUR, lw=3, label="path while some sphere is inside an object"),
            Line2D(
                [],
                [],
                color=COLLISION_COLOUR,
                ls="",
                marker="X",
                ms=10,
                mec="white",
                label="worst sphere at its worst τ",
            ),
        ]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8.5, frameon=False)
    fig.suptitle(f"{title(instance, label)}\n{dense_summary(data.dense)}", fontsize=11)
    fig.subplots_adjust(left=0.02, right=0.97, top=0.90, bottom=0.15, wspace=0.06)
    return save(fig, stem)


# ------------------------------------------------------------------------------------- time plots


def _mark_time(ax, data: Motion) -> None:
    ax.axvline(BOUNCE_TIME, color="0.55", ls=":", lw=1.0)
    for first, last in intervals(data.taus, data.clash):
        ax.axvspan(first, last, color=COLLISION_COLOUR, alpha=0.15, lw=0)


def joints_figure(
    instance: Instance, theta_b: np.ndarray, label: str, stem: Path, data: Motion | None = None
) -> list[Path]:
    """The arm's joints (ARoS: θ1…θ7) and the hand's (θ8…θ11; a parallel hand's travel in mm)
    over τ, in degrees; returns [png, pdf]."""
    theta_b = check_instance(instance, theta_b)
    data = data or motion(instance, theta_b)
    robot = instance.scene.robot
    degrees = np.where(robot.prismatic[:, None], data.theta, np.degrees(data.theta))
    fig = Figure(figsize=(9.0, 7.0))
    arm, hand = fig.subplots(2, 1, sharex=True, height_ratios=(1.6, 1.0))
    colours = matplotlib.colormaps["tab10"](np.arange(10))
    for j in range(robot.n_arm):
        arm.plot(data.taus, degrees[j], color=colours[j % 10], lw=1.6, label=f"θ{j + 1}")
    barrett = robot.hand.kind == "barrett"
    if barrett:
        spread_moves = bool(np.any(np.abs(degrees[7]) > 1e-9))
        shown = [j for j in HAND_JOINTS if j != 7 or spread_moves]
        styles, names = {7: "-", 8: "-", 9: "--", 10: ":"}, HAND_NAMES
    else:
        shown, spread_moves = list(range(robot.n_arm, robot.n_joints)), False
        styles, names = dict.fromkeys(shown, "-"), dict.fromkeys(shown, "finger travel")
    for n, j in enumerate(shown):
        hand.plot(data.taus, degrees[j], color=colours[n], lw=1.8, ls=styles[j], label=names[j])
    low, high = float(degrees[shown].min()), float(degrees[shown].max())
    if high - low < 10.0:  # flat fingers stay flat on the page
        middle = (low + high) / 2
        hand.set_ylim(middle - 6.0, middle + 6.0)
    for ax, what in ((arm, "arm joints (deg)"), (hand, "hand joints (deg)" if barrett else "fingers (mm)")):
        _mark_time(ax, data)
        ax.set_ylabel(what)
        ax.grid(True, lw=0.4, alpha=0.6)
        ax.ticklabel_format(axis="y", useOffset=False)
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8.5, frameon=False)
    hand.set_xlabel("normalised time τ = t/T")
    hand.set_xlim(0.0, 1.0)
    note = f"dotted line: t_b = {BOUNCE_TIME:g} (bounce posture)"
    if barrett and not spread_moves:
        note += "; θ8 (spread) = 0° throughout, not drawn"
    if data.clash.any():
        note += "; red band: some sphere inside an object"
    hand.text(0.0, -0.32, note, transform=hand.transAxes, fontsize=8, color="0.3")
    fig.suptitle(f"Joint angles — {title(instance, label)}", fontsize=11)
    fig.subplots_adjust(left=0.09, right=0.80, top=0.93, bottom=0.13, hspace=0.08)
    return save(fig, stem)


def speed_figure(
    instance: Instance, theta_b: np.ndarray, label: str, stem: Path, data: Motion | None = None
) -> list[Path]:
    """|dH/dt| (mm/s, T = 1 s) over τ; returns [png, pdf]."""
    theta_b = check_instance(instance, theta_b)
    data = data or motion(instance, theta_b)
    fig = Figure(figsize=(9.0, 4.8))
    ax = fig.subplots()
    _mark_time(ax, data)
    ax.plot(
        data.taus, data.direct_speed, color="0.45", ls="--", lw=1.3, label="direct movement only (θb = θ0)"
    )
    ax.plot(data.taus, data.speed, color="#1f77b4", lw=2.0, label=f"{label}: with the bounce posture θb")
    grid_speed = np.interp(data.grid_taus, data.taus, data.speed)
    ax.plot(data.grid_taus, grid_speed, "o", color="#1f77b4", ms=3.5, label="grid points τ_i")
    mark_metrics(ax, data.metrics)  # the speed peak and docs/motion.md's metrics
    handles, labels = ax.get_legend_handles_labels()
    handles.append(Line2D([], [], color="0.55", ls=":", lw=1.0))
    labels.append(f"t_b = {BOUNCE_TIME:g}")
    if data.clash.any():
        handles.append(Patch(color=COLLISION_COLOUR, alpha=0.15))
        labels.append("some sphere inside an object")
    ax.legend(
        handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=3, fontsize=8.5, frameon=False
    )
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, max(float(data.speed.max()), float(data.direct_speed.max())) * 1.12)
    ax.set_xlabel("normalised time τ = t/T")
    ax.set_ylabel(f"hand speed |dH/dt| (mm/s, T = {DURATION_S:g} s)")
    ax.grid(True, lw=0.4, alpha=0.6)
    ax.set_title(f"Hand speed — {title(instance, label)}", fontsize=11)
    fig.tight_layout()
    return save(fig, stem)


def figure_stem(instance: Instance, label: str) -> str:
    """File-name stem of an instance's figures, e.g. P1b_dt0.05_ipopt."""
    safe = "".join(ch if ch.isalnum() or ch in "-." else "_" for ch in label)
    return f"{instance.name}_dt{instance.bounce_grid.dt:g}_{safe}"


def motion_figures(
    instance: Instance,
    theta_b: np.ndarray,
    label: str,
    out_dir: Path,
    stem: str | None = None,
    data: Motion | None = None,
    working: list[list] | None = None,
) -> dict[str, list[Path]]:
    """The four figures of one motion into out_dir: {"scene"|"joints"|"speed"|"margins": [png, pdf]};
    `working` is an adaptive record's working set, marked on the margins."""
    stem = stem or figure_stem(instance, label)
    out_dir = Path(out_dir)
    data = data or motion(instance, theta_b)
    return {
        "scene": scene_figure(instance, theta_b, label, out_dir / f"{stem}_scene", data),
        "joints": joints_figure(instance, theta_b, label, out_dir / f"{stem}_joints", data),
        "speed": speed_figure(instance, theta_b, label, out_dir / f"{stem}_speed", data),
        "margins": margins_figure(instance, theta_b, label, out_dir / f"{stem}_margins", working, data.dense),
    }
