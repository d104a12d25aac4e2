"""What `aros-bench list problems` shows: each instance with its size, counted from its model."""

from __future__ import annotations

from .models.catalog import paper_instances, resolve_instance
from .models.instance import bounce_posture_instance
from .models.pyomo_model import build_model
from .motion import time_grid


def problem_listing() -> list[dict]:
    rows = []
    for scene, part, dt in paper_instances():
        if part == "b" and scene.reference is None:
            # M and n_vars do not depend on θf; until the scene has its [reference],
            # count them on a model that moves to the home posture.
            instance = bounce_posture_instance(scene, time_grid(dt), scene.robot.theta_home_rad)
        else:
            instance = resolve_instance(scene, part, dt)
        problem = build_model(instance)
        rows.append(
            {
                "problem": instance.name,
                "part": part,
                "scene": scene.name,
                "dt": dt,
                "n_vars": problem.n_vars,
                "M": problem.M,
            }
        )
    return rows
