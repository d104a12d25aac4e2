"""Table 3 and the motion table key an instance by its scene (scene_sha256), not its name alone: a
packaged P2b and a user scene also named P2 are two instances (issue 22 item 18)."""

from __future__ import annotations

import io

import pandas as pd
from support.records import record

from aros_bench.report import motion_table, table3
from aros_bench.report.tables import render

PACKAGED = {"scene_file": "/problems/P2.toml", "scene_sha256": "a" * 64}
MINE = {"scene_file": "/home/me/P2.toml", "scene_sha256": "b" * 64}


def two_p2b(**overrides) -> list[dict]:
    """The same problem name from two scene files, told apart by their objectives."""
    return [
        record(scene="P2", objective=1.0, **PACKAGED, **overrides),
        record(scene="P2", objective=2.0, **MINE, **overrides),
    ]


def test_table3_keeps_both_instances_of_one_name():
    table = table3.rows(two_p2b())
    assert len(table) == 2
    assert sorted(table["objective"]) == [1.0, 2.0]
    assert table["problem"].nunique() == 2
    assert any("aaaaaaaa" in p for p in table["problem"]) and any("bbbbbbbb" in p for p in table["problem"])


def test_table3_markdown_and_csv_show_both():
    records = two_p2b()
    text = render(records, 3)
    assert "1.000000" in text and "2.000000" in text
    assert "aaaaaaaa" in text and "bbbbbbbb" in text
    assert len(pd.read_csv(io.StringIO(render(records, 3, "csv")))) == 2


def test_one_scene_keeps_its_plain_name():
    records = [record(scene="P2", **PACKAGED), record(scene="P2", solver="snopt", **PACKAGED)]
    assert set(table3.rows(records)["problem"]) == {"P2b"}
    assert set(motion_table.rows(records)["problem"]) == {"P2b"}


def test_motion_table_labels_each_instance_by_its_scene():
    table = motion_table.rows(two_p2b(straightness=1.1))
    assert len(table) == 2 and table["problem"].nunique() == 2
    text = render(two_p2b(straightness=1.1), "motion")
    assert "aaaaaaaa" in text and "bbbbbbbb" in text
