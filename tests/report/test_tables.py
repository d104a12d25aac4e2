"""Tables 1 and 2 (aros_bench.report.tables) from synthetic records only."""

from __future__ import annotations

import io
import random

import pandas as pd
import pytest
from support.cli import aros
from support.records import record

from aros_bench.judge.status import STATUSES
from aros_bench.report.cells import CSV_COLUMNS, SOLVER_ORDER
from aros_bench.report.format import EMPTY
from aros_bench.report.tables import render
from aros_bench.store.records import RECORD_KEYS


def md_blocks(text: str, table: int) -> list[list[list[str]]]:
    """The markdown grids under "**Table <table>.**": rows of stripped cells, the rule dropped."""
    section = text.split(f"**Table {table}.**", 1)[1].split("**Table ", 1)[0]
    blocks, current = [], []
    for line in section.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= set("-:") for c in cells):
                current.append(cells)
        elif current:
            blocks.append(current)
            current = []
    if current:
        blocks.append(current)
    return blocks


def table2_cells(text: str) -> dict[str, dict[str, str]]:
    """{solver: {header: cell}} over every half of Table 2."""
    out: dict[str, dict[str, str]] = {}
    for header, *rows in md_blocks(text, 2):
        for row in rows:
            out.setdefault(row[0], {}).update(dict(zip(header[1:], row[1:], strict=True)))
    return out


def table1_cells(text: str) -> dict[str, dict[str, tuple[str, str]]]:
    """{solver: {header: (Obj., CPU)}}."""
    [[header, sub, *rows]] = md_blocks(text, 1)
    assert sub[1:3] == ["Obj.", "CPU(sec.)"]
    heads = header[1::2]
    return {row[0]: {h: (row[1 + 2 * i], row[2 + 2 * i]) for i, h in enumerate(heads)} for row in rows}


P1B = "P1b Δ=0.1 (M=579)"
P1A = "P1a (M=45)"

# Every status, with its variants: (overrides, Table 2 cell, Table 1 (Obj., CPU)).
# The objective 1.234567 is the column's only optimal (collision-free) one, so it is bold.
NOT_FEASIBLE = {"max_violation": 0.1}
CASES = {
    "optimal": [
        ({}, "**1.234567**/0.500", ("**1.234567**", "0.500")),
        ({"collision_free": False}, "1.234567/0.500°", None),
    ],
    "feasible": [
        ({"solver_status": "Solved_To_Acceptable_Level"}, "1.234567/0.500*", ("1.234567*", "0.500"))
    ],
    "time_limit": [
        ({}, "1.234567/0.500*", ("1.234567*", "0.500")),
        (NOT_FEASIBLE, "†", ("†", EMPTY)),
        ({"objective": None, "max_violation": None}, "†", ("†", EMPTY)),
    ],
    "local_infeasibility": [
        (NOT_FEASIBLE, "1.234567/0.500#", ("1.234567#", "0.500")),
        ({"objective": None, "max_violation": None}, "#", ("#", EMPTY)),
    ],
    "infeasible_point": [(NOT_FEASIBLE, "†", ("†", EMPTY))],
    "iteration_limit": [(NOT_FEASIBLE, "†", ("†", EMPTY))],
    "failed": [({"objective": None, "max_violation": None, "x": None}, "†", ("†", EMPTY))],
    "error": [
        ({"objective": None, "cpu_s": None, "max_violation": None, "message": "boom"}, "†", ("†", EMPTY))
    ],
    "not_installed": [({"objective": None, "cpu_s": None, "max_violation": None}, "‡", ("‡", EMPTY))],
    "skipped": [({"objective": None, "cpu_s": None, "max_violation": None}, "‡", ("‡", EMPTY))],
}


def test_record_helper_fills_every_key():
    assert set(record()) == set(RECORD_KEYS)
    assert set(record(part="a")) == set(RECORD_KEYS)


def test_cases_cover_every_status():
    assert set(CASES) == set(STATUSES)


def _case_records(part: str) -> tuple[list[dict], dict[str, tuple]]:
    records, expected = [], {}
    for status, variants in CASES.items():
        for i, (overrides, cell2, cell1) in enumerate(variants):
            if part == "a" and cell1 is None:
                continue
            solver = f"s-{status}-{i}"
            records.append(
                record(
                    **{"part": part, "solver": solver, "status": status, "objective": 1.234567, **overrides}
                )
            )
            expected[solver] = cell2 if part == "b" else cell1
    # a solver with a record elsewhere only: no record in this column → ‡
    other = "P2b" if part == "b" else "P2a"
    records.append(record(part=part, scene="P2", problem=other, solver="s-elsewhere"))
    return records, expected


def test_every_status_marks_its_table2_cell():
    records, expected = _case_records("b")
    cells = table2_cells(render(records, table=2))
    for solver, text in expected.items():
        assert cells[solver][P1B] == text, solver
    assert cells["s-elsewhere"][P1B] == "‡"
    assert cells["s-optimal-0"]["P2b Δ=0.1 (M=768)"] == "‡"


def test_every_status_marks_its_table1_cell():
    records, expected = _case_records("a")
    cells = table1_cells(render(records, table=1))
    for solver, pair in expected.items():
        assert cells[solver][P1A] == pair, solver
    assert cells["s-elsewhere"][P1A] == ("‡", EMPTY)
    assert all("°" not in obj for by in cells.values() for obj, _ in by.values())


def test_bold_goes_to_lowest_optimal_collision_free_pb():
    records = [
        record(solver="ipopt", objective=2.0),
        record(solver="snopt", objective=1.0, collision_free=False),  # lower, but collides
        record(solver="bonmin", objective=0.5, status="feasible"),  # lower, but not converged
        record(solver="scip", objective=0.4, status="time_limit"),  # lower, feasible point only
        record(solver="cyipopt", objective=2.0 + 1e-7),  # the same solution within 1e-6 + 1e-6·|f|
        record(solver="couenne", objective=2.1),
    ]
    cells = table2_cells(render(records, table=2))
    assert cells["ipopt"][P1B] == "**2.000000**/0.500"
    assert cells["cyipopt"][P1B] == "**2.000000**/0.500"
    assert cells["snopt"][P1B] == "1.000000/0.500°"
    assert cells["bonmin"][P1B] == "0.500000/0.500*"
    assert cells["scip"][P1B] == "0.400000/0.500*"
    assert cells["couenne"][P1B] == "2.100000/0.500"
    latex = render(records, table=2, fmt="latex")
    assert latex.count(r"\textbf{") == 2
    assert r"\textbf{2.000000}/0.500" in latex
    tidy = pd.read_csv(io.StringIO(render(records, fmt="csv")))
    assert set(tidy.loc[tidy["best"], "solver"]) == {"ipopt", "cyipopt"}


def test_bold_in_table1_ignores_feasible_only():
    records = [
        record(part="a", solver="ipopt", objective=4.579811),
        record(part="a", solver="snopt", objective=5.913691),
        record(part="a", solver="bonmin", objective=1.0, status="feasible"),
        record(part="a", solver="scip", objective=0.5, status="local_infeasibility", max_violation=0.2),
    ]
    cells = table1_cells(render(records, table=1))
    assert cells["ipopt"][P1A] == ("**4.579811**", "0.500")
    assert cells["snopt"][P1A] == ("5.913691", "0.500")
    assert cells["bonmin"][P1A] == ("1.000000*", "0.500")
    assert cells["scip"][P1A] == ("0.500000#", "0.500")


def _repeats(part: str) -> list[dict]:
    """Three repeats, out of order: an iteration limit, then two optimal with different objectives."""
    return [
        record(part=part, repeat=2, objective=1.4, cpu_s=2.0),
        record(part=part, repeat=0, status="iteration_limit", objective=5.0, max_violation=1.0, cpu_s=1.0),
        record(part=part, repeat=1, objective=1.5, cpu_s=9.0),
    ]


def test_repeats_median_cpu_and_first_repeat_with_best_status():
    # median CPU 2.000 (not the mean 4.000); objective of repeat 1, the first optimal one
    assert table2_cells(render(_repeats("b"), table=2))["ipopt"][P1B] == "**1.500000**/2.000"
    assert table1_cells(render(_repeats("a"), table=1))["ipopt"][P1A] == ("**1.500000**", "2.000")
    tidy = pd.read_csv(io.StringIO(render(_repeats("b"), fmt="csv")))
    assert tidy.loc[0, "repeats"] == 3
    assert tidy.loc[0, "status"] == "optimal"
    assert tidy.loc[0, "cpu_s"] == pytest.approx(2.0)
    assert tidy.loc[0, "objective"] == pytest.approx(1.5)


def test_headers_carry_m_and_columns_are_ordered():
    records = [
        record(part="a", scene="P2", solver="ipopt"),
        record(part="a", scene="P1", solver="ipopt"),
        record(scene="P1", dt=0.025),
        record(scene="P2", dt=0.1),
        record(scene="P1", dt=0.1),
        record(scene="P1", dt=0.05),
    ]
    text = render(records)
    [[header1, *_]] = md_blocks(text, 1)
    assert header1 == ["Solver", "P1a (M=45)", "", "P2a (M=66)", ""]
    [[header2, *_]] = md_blocks(text, 2)
    assert header2 == [
        "Solver",
        "P1b Δ=0.1 (M=579)",
        "P1b Δ=0.05 (M=1199)",
        "P1b Δ=0.025 (M=2439)",
        "P2b Δ=0.1 (M=768)",
    ]
    latex = render(records, fmt="latex")
    assert r"P1a ($M=45$)" in latex
    assert r"$\Delta=0.025$ ($M=2439$)" in latex


def test_table2_is_split_into_halves_as_in_the_paper():
    records = [
        record(scene=s, problem=f"{s}b", solver=v)
        for s in ("P4", "P1", "P3", "P2")
        for v in ("snopt", "ipopt")
    ]
    blocks = md_blocks(render(records, table=2), 2)
    assert [b[0][1:] for b in blocks] == [
        ["P1b Δ=0.1 (M=579)", "P2b Δ=0.1 (M=768)"],
        ["P3b Δ=0.1 (M=999)", "P4b Δ=0.1 (M=999)"],
    ]
    assert [[row[0] for row in b[1:]] for b in blocks] == [["ipopt", "snopt"]] * 2
    latex = render(records, table=2, fmt="latex")
    assert latex.count(r"\begin{tabular}") == 1
    assert r"\multicolumn{1}{c}{P3b}" in latex


def test_all_three_formats_render_both_tables():
    records = [record(part="a", solver="ipopt"), record(part="a", solver="snopt", objective=2.0), record()]
    markdown = render(records)
    assert markdown.index("**Table 1.**") < markdown.index("**Table 2.**")
    assert "°" not in markdown.split("**Table 2.**")[0]  # Table 1's footnote has no °
    for note in (
        "converged to a point of local infeasibility",
        "feasible, not converged",
        "not available here",
    ):
        assert markdown.count(note) == 2
    assert "collides between grid points (dense check)" in markdown
    assert "M - number of constraints" in markdown
    assert "median over repeats" in markdown
    assert not any(line.startswith("#") for line in markdown.splitlines())  # no accidental heading

    latex = render(records, fmt="latex")
    assert latex.count(r"\begin{tabular}") == 2
    assert latex.count(r"\toprule") == latex.count(r"\bottomrule") == 2
    assert r"\midrule" in latex
    assert latex.count(r"\textbf{1.000000}") == 2
    assert r"$\dagger$" in latex and r"$\ddagger$" in latex

    csv = render(records, fmt="csv")
    tidy = pd.read_csv(io.StringIO(csv))
    assert tuple(tidy.columns) == CSV_COLUMNS
    assert len(tidy) == 2 + 1
    assert list(tidy["table"]) == [1, 1, 2]
    assert list(tidy["M"]) == [45, 45, 579]
    assert tidy.loc[0, "dt"] != tidy.loc[0, "dt"]  # NaN: Pa has no Δ
    assert tidy["mark"].isna().all()  # optimal: no mark (an empty field)
    only1 = pd.read_csv(io.StringIO(render(records, table=1, fmt="csv")))
    assert set(only1["table"]) == {1}
    assert "**Table 2.**" not in render(records, table=1)
    assert "**Table 1.**" not in render(records, table=2)


def test_starts_first_uses_start_zero_only():
    records = [record(solver="ipopt", objective=2.0), record(solver="ipopt", start=1, objective=1.0)]
    assert table2_cells(render(records))["ipopt"][P1B] == "**2.000000**/0.500"


def test_starts_best_picks_best_verified_start_and_counts_best_known():
    a = "ipopt"
    b = "snopt"
    records = [
        record(solver=a, start=0, objective=2.0, cpu_s=0.1),
        record(solver=a, start=1, objective=1.0, cpu_s=0.2),
        record(solver=a, start=2, objective=1.0 + 5e-7, cpu_s=0.3),  # reaches the best known
        record(solver=a, start=3, status="failed", objective=None, max_violation=None),
        # lower objectives that are not the best known: colliding, feasible only
        record(solver=b, start=0, objective=0.5, collision_free=False, cpu_s=0.4),
        record(solver=b, start=1, objective=0.3, status="feasible", cpu_s=0.5),
        record(solver="bonmin", start=0, status="iteration_limit", max_violation=1.0),
        record(solver="bonmin", start=1, status="iteration_limit", max_violation=1.0),
    ]
    cells = table2_cells(render(records, table=2, starts="best"))
    assert cells[a][P1B] == "**1.000000**/0.200 (2/4)"
    assert cells[b][P1B] == "0.500000/0.400° (0/2)"  # an optimal (colliding) start beats a feasible one
    assert cells["bonmin"][P1B] == "† (0/2)"
    assert table2_cells(render(records, table=2))[a][P1B] == "**2.000000**/0.100"
    tidy = pd.read_csv(io.StringIO(render(records, fmt="csv", starts="best")))
    row = tidy.set_index("solver").loc[a]
    assert (row["start"], row["starts_run"], row["starts_at_best"]) == (1, 4, 2)
    text = render(records, table=2, starts="best")
    assert "(k/n)" in text and "best verified start" in text

    pa = [record(part="a", solver=a, start=s, objective=f) for s, f in enumerate((3.0, 2.5, 2.5, 4.0))]
    pa.append(record(part="a", solver=b, start=0, objective=2.5))
    pa.append(record(part="a", solver=b, start=1, objective=2.0, status="feasible"))
    cells1 = table1_cells(render(pa, table=1, starts="best"))
    assert cells1[a][P1A] == ("**2.500000** (2/4)", "0.500")
    assert cells1[b][P1A] == ("**2.500000** (1/2)", "0.500")


def test_row_order():
    extra = ["zeta", "ampl:ripopt", "alpha"]
    solvers = [*SOLVER_ORDER, *extra]
    shuffled = solvers[:]
    random.Random(1).shuffle(shuffled)
    records = [record(solver=s) for s in shuffled] + [record(part="a", solver=s) for s in shuffled]
    expected = [*SOLVER_ORDER, "alpha", "ampl:ripopt", "zeta"]
    text = render(records)
    assert [row[0] for row in md_blocks(text, 2)[0][1:]] == expected
    assert [row[0] for row in md_blocks(text, 1)[0][2:]] == expected
    assert SOLVER_ORDER[:4] == ("ipopt-lbfgs", "ipopt", "cyipopt", "snopt")


def test_jobs_footnote_only_when_a_record_ran_in_parallel():
    assert "not comparable" not in render([record()])
    text = render([record(), record(solver="snopt", jobs=2)], table=2)
    assert "timings under -j N > 1 are not comparable" in text
    assert "not comparable" in render([record(jobs=2)], fmt="latex")


def test_no_records_and_bad_arguments():
    assert "No Pa records." in render([], table=1)
    assert "No Pb records." in render([], table=2, fmt="latex")
    assert tuple(pd.read_csv(io.StringIO(render([], fmt="csv"))).columns) == CSV_COLUMNS
    for kwargs in ({"table": 4}, {"fmt": "html"}, {"starts": "all"}):
        with pytest.raises(ValueError):
            render([record()], **kwargs)


def test_scenes_sharing_a_problem_name_stay_apart():
    packaged = record(
        part="a",
        problem="P1a",
        dt=None,
        N_T=None,
        scene_sha256="a" * 64,
        scene_file="/x/problems/P1.toml",
        objective=1.0,
    )
    variant = record(
        part="a",
        problem="P1a",
        dt=None,
        N_T=None,
        scene_sha256="b" * 64,
        scene_file="/y/variant.toml",
        objective=5.0,
    )
    text = render([packaged, variant], table=1)
    assert "P1a (P1.toml aaaaaaaa)" in text
    assert "P1a (variant.toml bbbbbbbb)" in text
    assert "1.000000" in text and "5.000000" in text


def test_tables_1_2_take_fixed_grids_only_and_table_3_shows_both():
    fixed = record(problem="P1b", solver="ipopt", objective=0.5)
    adaptive = record(
        problem="P1b", solver="ipopt", objective=0.25, grid="adaptive", certified=True, rounds=4,
        working_set=[[0.5, 16, "column"]], instants=[0.5], rows_final=400,
    )  # fmt: skip
    both = render([fixed, adaptive], table=2, fmt="csv")
    assert "0.25" not in both and "0.5" in both
    markdown = render([fixed, adaptive], table=3)
    lines = [line for line in markdown.splitlines() if line.startswith("| ipopt")]
    assert len(lines) == 2 and "adaptive from Δ=0.1 (4 rounds)" in lines[1] and "yes" in lines[1]
    assert lines[0].split("|")[-2].strip() == EMPTY  # certificate not asked on the fixed grid
    csv_text = render([fixed, adaptive], table=3, fmt="csv")
    assert csv_text.splitlines()[0].startswith("problem,solver,grid,dt,N_T,status,objective")
    assert render([fixed, adaptive], table=3, fmt="latex").count(r"\\") >= 3


def test_a_start0_cell_its_perturbed_copies_disagree_with_is_marked_a_coin_flip():
    """8 copies: ipopt's P1b agree 8/8 (stable), scipy-slsqp's agree 6/8 (a coin-flip, < 7/8)."""
    records = [record(solver="ipopt"), record(solver="scipy-slsqp", objective=0.5)]
    records += [record(solver="ipopt", perturbation=p) for p in range(1, 9)]
    records += [
        record(solver="scipy-slsqp", perturbation=p, objective=0.5 if p <= 6 else 0.7) for p in range(1, 9)
    ]
    text = render(records, table=2)
    rows = {row[0]: row[1] for row in md_blocks(text, 2)[0][1:]}
    assert rows["scipy-slsqp"].endswith("?") and not rows["ipopt"].endswith("?")
    assert "? coin-flip" in text
    assert "$^{?}$" in render(records, table=2, fmt="latex")
    frame = pd.read_csv(io.StringIO(render(records, table=2, fmt="csv")))
    assert frame.set_index("solver")["coin_flip"].to_dict() == {"ipopt": False, "scipy-slsqp": True}
    plain = render([r for r in records if r["perturbation"] is None], table=2)
    assert "?" not in plain and "coin-flip" not in plain  # no copies: no verdict to mark


def test_starts_best_on_a_one_start_run_says_so():
    """Item 12: --starts best on a run of start 0 alone says it has one start."""
    paper = aros("table", "results/paper", "--starts", "best")
    assert paper.code == 0 and "has one start per solve" in paper.err
    robustness = aros("table", "results/robustness", "--starts", "best")
    assert robustness.code == 0 and "one start" not in robustness.err
