"""`table --table robots` (report/robots_table.py) and Tables 1–2 of several robots (issue 26): each
robot ranked over what every robot has, and no column of one robot set in another's table."""

from __future__ import annotations

import json
import math

import pytest
from support.records import record

from aros_bench.cli.app import main
from aros_bench.errors import UserError
from aros_bench.judge.record_view import views
from aros_bench.report.robots_table import kendall_tau, ranks, robots_model
from aros_bench.report.sgm import SgmRow
from aros_bench.report.tables import render

SOLVERS = ("ipopt", "snopt", "uno-filtersqp")


def _runs(panda_cpu: dict[str, float], aros_cpu: dict[str, float]) -> list[dict]:
    """Pa and Pb Δ=0.1 on both robots; ARoS also Pb Δ=0.05, which the Panda lacks."""
    out = []
    for robot, cpu in (("aros", aros_cpu), ("panda", panda_cpu)):
        prefix = "" if robot == "aros" else "panda-"
        for solver in SOLVERS:
            for part in ("a", "b"):
                scene = f"{prefix}P1"
                out.append(
                    record(
                        scene=scene, part=part, solver=solver, cpu_s=cpu[solver], robot=robot, time_limit_s=60
                    )
                )
        if robot == "aros":
            out.append(record(scene="P1", dt=0.05, solver="ipopt", cpu_s=0.1, robot=robot, time_limit_s=60))
    return out


def test_ranks_share_ties_and_skip_the_untimed():
    rows = [
        SgmRow(s, t, None, True, 0, 0, 0, 0, 0) for s, t in (("a", 2.0), ("b", 1.0), ("c", 2.0), ("d", None))
    ]
    assert ranks(rows) == {"b": 1, "a": 2, "c": 2}


def test_kendall_tau_is_one_for_the_same_order_and_minus_one_reversed():
    assert kendall_tau({"a": 1, "b": 2, "c": 3}, {"a": 1, "b": 2, "c": 3})[0] == pytest.approx(1.0)
    assert kendall_tau({"a": 1, "b": 2, "c": 3}, {"a": 3, "b": 2, "c": 1})[0] == pytest.approx(-1.0)
    assert kendall_tau({"a": 1, "b": 2}, {"a": 1, "b": 2}) == (None, 2)


def test_each_robot_is_ranked_over_the_instance_kinds_every_robot_has():
    aros = {"ipopt": 1.0, "snopt": 4.0, "uno-filtersqp": 0.5}
    panda = {"ipopt": 2.0, "snopt": 0.2, "uno-filtersqp": 8.0}
    model = robots_model(views(_runs(panda, aros)))
    assert model.robots == ("aros", "panda")
    assert ("aros", ("b", 0.05, "fixed")) in model.left_kinds  # the Panda has no Δ=0.05: left out
    assert all(r.dt != 0.05 for r in model.matched["aros"])
    for robot, cpu in (("aros", aros), ("panda", panda)):
        for solver, t in cpu.items():
            row = model.row(robot, solver)
            assert row is not None and row.sgm_s == pytest.approx(t)  # both pairs at the same CPU
    assert model.ranks["aros"] == {"uno-filtersqp": 1, "ipopt": 2, "snopt": 3}
    assert model.ranks["panda"] == {"snopt": 1, "ipopt": 2, "uno-filtersqp": 3}
    text = render(_runs(panda, aros), table="robots")
    assert "aros against panda: -1.00 over 3 solvers" in text  # the order reversed


def test_a_solver_absent_on_one_robot_is_left_out_of_both():
    records = _runs({s: 1.0 for s in SOLVERS}, {s: 1.0 for s in SOLVERS})
    records = [r for r in records if not (r["robot"] == "panda" and r["solver"] == "snopt")]
    model = robots_model(views(records))
    assert "snopt" not in model.solvers and ("aros", "snopt") in model.left_solvers
    assert all(r.solver != "snopt" for r in model.matched["aros"])


def test_the_coin_flip_rate_counts_verdicts_whose_copies_disagree():
    records = _runs({s: 1.0 for s in SOLVERS}, {s: 1.0 for s in SOLVERS})
    for copy in range(8):  # ipopt's panda Pa: 2 of 8 copies fail, a coin-flip; snopt's: all agree
        failed = copy < 2
        records.append(
            record(
                scene="panda-P1",
                part="a",
                solver="ipopt",
                robot="panda",
                perturbation=copy,
                status="failed" if failed else "optimal",
                objective=None if failed else 1.0,
            )
        )
        records.append(record(scene="panda-P1", part="a", solver="snopt", robot="panda", perturbation=copy))
    model = robots_model(views(records))
    assert model.coin_flips == {"aros": (0, 0), "panda": (1, 2)}
    assert "1 of 2 verdicts with perturbed copies are coin-flips (50%)" in render(records, table="robots")


def test_records_of_one_robot_or_of_robots_with_nothing_in_common_are_refused():
    records = _runs({s: 1.0 for s in SOLVERS}, {s: 1.0 for s in SOLVERS})
    with pytest.raises(UserError, match="aros's alone"):
        render([r for r in records if r["robot"] == "aros"], table="robots")
    apart = [r for r in records if r["robot"] == "aros" and r["part"] == "a"]
    apart += [r for r in records if r["robot"] == "panda" and r["part"] == "b"]
    with pytest.raises(UserError, match="no instance kind, start and solver in common"):
        render(apart, table="robots")


def test_only_the_starts_every_robot_has_are_ranked():
    records = _runs({s: 1.0 for s in SOLVERS}, {s: 1.0 for s in SOLVERS})
    records += [  # the Panda's start 1 is slow for ipopt; ARoS has no start 1
        record(
            scene="panda-P1", part="a", solver=s, robot="panda", start=1, cpu_s=50.0 if s == "ipopt" else 1.0
        )
        for s in SOLVERS
    ]
    model = robots_model(views(records))
    assert model.left_starts == (("panda", 1),)
    row = model.row("panda", "ipopt")
    assert row is not None and row.sgm_s == pytest.approx(1.0)


def test_tables_1_2_give_each_robot_its_own_table():
    records = _runs({s: 1.0 for s in SOLVERS}, {s: 1.0 for s in SOLVERS})
    text = render(records)
    titles = [line for line in text.splitlines() if line.startswith("**Table")]
    assert len(titles) == 4 and sum("on panda" in t for t in titles) == 2
    aros_table1 = text.split("**Table 1.**")[1]
    assert "panda-P1a" not in aros_table1  # ARoS's Table 1 holds no Panda column
    only_aros = render([r for r in records if r["robot"] == "aros"])
    assert text.startswith(only_aros.split("**Table 2.**")[0])  # ARoS's table reads as it did alone


def test_the_table_command_reads_several_runs(tmp_path, capsys):
    records = _runs({"ipopt": 2.0, "snopt": 0.2, "uno-filtersqp": 8.0}, {s: 1.0 for s in SOLVERS})
    for robot in ("aros", "panda"):
        (tmp_path / robot).mkdir()
        mine = [json.dumps(r) + "\n" for r in records if r["robot"] == robot]
        (tmp_path / robot / "records.jsonl").write_text("".join(mine))
    assert main(["table", str(tmp_path / "aros"), str(tmp_path / "panda"), "--table", "robots"]) == 0
    out = capsys.readouterr().out
    assert "| panda SGM CPU (s)" in out and "aros against panda" in out


def test_the_largest_excursion_is_a_revolute_joints_not_the_fingers_travel_in_mm():
    from aros_bench.report.motion_table import rows as motion_rows

    spans = [0.1, 0.2, 1.5, 0.3, 0.2, 0.4, 0.5, 19.0]  # 7 arm joints (rad), the finger opening (mm)
    panda = record(scene="panda-P1", robot="panda", joint_excursion_rad=spans)
    aros = record(joint_excursion_rad=[0.1] * 10 + [2.0])  # ARoS's hand joints are revolute
    frame = motion_rows([panda, aros])
    found = {row.problem: row for row in frame.itertuples(index=False)}
    assert found["panda-P1b"].excursion_joint == 3
    assert found["panda-P1b"].excursion_max_deg == pytest.approx(math.degrees(1.5))
    assert found["panda-P1b"].joint_excursion_rad8 == 19.0 and math.isnan(
        found["panda-P1b"].joint_excursion_rad9
    )
    assert found["P1b"].excursion_joint == 11 and found["P1b"].joint_excursion_rad11 == 2.0
    unknown = record(scene="X1", robot="nosuchrobot", joint_excursion_rad=spans)
    assert motion_rows([unknown]).iloc[0]["excursion_max_deg"] is None  # no unit known: no angle


def test_certified_motions_are_summarised_per_robot_and_uncertified_ones_left_out():
    records = []
    for robot, straightness in (("aros", (1.2, 1.4, 9.0)), ("panda", (1.0, 1.1, 9.0))):
        scene = "P1" if robot == "aros" else "panda-P1"
        for k, value in enumerate(straightness):
            certified = k < 2  # the third, uncertified, must not move the median
            records.append(
                record(
                    scene=scene,
                    robot=robot,
                    solver=SOLVERS[k],
                    grid="adaptive",
                    certified=certified,
                    straightness=value,
                    speed_peak_tau=0.5,
                    speed_skew=-0.1,
                )
            )
    model = robots_model(views(records))
    assert model.motions["aros"][:2] == (2, 1) and model.motions["aros"][2]["straightness"] == pytest.approx(
        1.3
    )
    assert model.motions["panda"][2]["straightness"] == pytest.approx(1.05)
    assert "panda's 2 certified motions on 1 instances" in render(records, table="robots")


def test_a_motion_many_solvers_land_on_counts_once_per_instance():
    records = []
    metrics = {"certified": True, "grid": "adaptive", "speed_peak_tau": 0.5, "speed_skew": 0.0}
    for robot in ("aros", "panda"):
        scene = "P1" if robot == "aros" else "panda-P1"
        for solver in SOLVERS:  # three solvers on the same P1 motion, one on P2
            records.append(record(scene=scene, robot=robot, solver=solver, straightness=1.1, **metrics))
        other = scene.replace("P1", "P2")
        records.append(record(scene=other, robot=robot, solver="ipopt", straightness=2.0, **metrics))
        copy = record(scene=scene, robot=robot, solver="ipopt", straightness=9.0, perturbation=0, **metrics)
        records.append(copy)
    count, instances, median = robots_model(views(records)).motions["panda"]
    assert (count, instances) == (4, 2)  # the perturbed copy is not a motion of its own
    assert median["straightness"] == pytest.approx((1.1 + 2.0) / 2)  # not the pooled median, 1.1
