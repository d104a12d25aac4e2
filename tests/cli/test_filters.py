"""--problem and --solver on table, compare and report keep only the records they name."""

from support.cli import aros, assert_one_line_exit_2


def test_table_compare_and_report_filter_by_problem_and_solver(tmp_path):
    """Item 13: --problem/--solver on table, compare and report keep only those records."""
    shown = aros("table", "results/paper", "--table", "1", "--problem", "P1a,P2a", "--solver", "ipopt")
    assert shown.code == 0
    text = shown.out
    assert "P1a (M=45)" in text and "P2a (M=66)" in text and "P3a" not in text
    assert "| ipopt " in text and "snopt" not in text
    compared = aros(
        "compare", "results/paper", "results/robustness", "--problem", "P3b", "--solver", "ipopt", "--json"
    )
    assert compared.code == 0
    rows = [line for line in compared.out.splitlines() if line.strip()]
    assert rows and all('"problem": "P3b"' in row and '"solver": "ipopt"' in row for row in rows)
    page = tmp_path / "r.md"
    assert (
        aros("report", "results/paper", "--out", page, "--no-figures", "--solver", "uno-filtersqp").code == 0
    )
    assert "uno-filtersqp" in page.read_text() and "| scipy-slsqp" not in page.read_text()
    misspelt = aros("table", "results/paper", "--solver", "ipopt-lbgfs")
    assert_one_line_exit_2(misspelt, "keep no record")
