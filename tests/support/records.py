"""Synthetic records: `record(**overrides)` is a complete record (every RECORD_KEYS key) of an
optimal, collision-free P1b Δ=0.1 ipopt solve, for tables, statistics and profiles built from
records made here rather than by a solve."""

from __future__ import annotations

from aros_bench.store.records import RECORD_KEYS

SCENE_M = {"P1": (45, {0.1: 579, 0.05: 1199, 0.025: 2439}), "P2": (66, {0.1: 768, 0.05: 1598, 0.025: 3258})}


def record(**overrides) -> dict:
    """A complete record (every RECORD_KEYS key) for an optimal, collision-free P1b Δ=0.1 solve;
    `part="a"` gives a Pa record. Keyword arguments override any key."""
    part = overrides.get("part", "b")
    scene = overrides.get("scene", "P1")
    m_a, m_b = SCENE_M.get(scene, (45, {}))  # other scenes: M = 45 (Pa) or 999 (Pb)
    dt = overrides.get("dt", 0.1 if part == "b" else None)
    x = [0.1 * i for i in range(11)]
    base = {
        "run_id": "20260101T000000000000Z",
        "timestamp": "2026-01-01T00:00:00+00:00",
        "problem": f"{scene}{part}",
        "scene": scene,
        "scene_file": f"/problems/{scene}.toml",
        "scene_sha256": "0" * 64,
        "part": part,
        "dt": dt,
        "N_T": round(1 / dt) if dt else None,
        "n_vars": 10 if part == "b" else 7,
        "M": m_b.get(dt, 999) if part == "b" else m_a,
        "rows_to_solver": 100,
        "solver": "ipopt",
        "solver_version": "1.0",
        "options": {},
        "repeat": 0,
        "status": "optimal",
        "solver_status": "Solve_Succeeded",
        "message": None,
        "objective": 1.0,
        "cpu_s": 0.5,
        "wall_s": 0.5,
        "build_s": 0.1,
        "iterations": 10,
        "evaluations": {"f": 11, "g": 11, "jac": 11, "hess": 10},
        "max_violation": 1e-9,
        "feas_tol": 1e-6,
        "dense_min_margin": 1.2 if part == "b" else None,
        "dense_where": {"tau": 0.5, "sphere": 1, "object": "column"} if part == "b" else None,
        "joint_excess": 0.0 if part == "b" else None,
        "collision_free": True if part == "b" else None,
        "primal_bound": None,
        "dual_bound": None,
        "gap": None,
        "x": x,
        "theta_f": x,
        "start": 0,
        "start_x": x,
        "jobs": 1,
        "provenance": {
            "platform": "test",
            "cpu": "test",
            "python": "3.11",
            "packages": {},
            "git_commit": None,
        },
        "schema_version": 4,
        "check_s": 0.01,
        "plan_s": 0.5,  # = cpu_s on a fixed grid
        "judge_s": 0.01,
        "eval_s": 0.2,
        "solver_s": 0.8,
        "engine": "c",
        "grid": "fixed",
        "certified": None,
        "certified_min_margin": None,
        "certified_where": None,
        "rounds": None,
        "working_set": None,
        "instants": None,
        "rows_final": None,
        "perturbation": None,
        "straightness": None,
        "speed_peak_tau": None,
        "speed_skew": None,
        "jerk_cost": None,
        "joint_excursion_rad": None,
        "time_limit_s": None,
        "form": "trig",
        "bound_contradicted": None,
        "bound_trace": None,
        "robot": "aros",
        "robot_sha256": None,
    }
    unknown = set(overrides) - set(RECORD_KEYS)
    assert not unknown, unknown
    base.update(overrides)
    return base
