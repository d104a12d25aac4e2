"""--problem and --solver on table, compare and report keep only the records they name."""

from __future__ import annotations

from aros_bench.cli.app import main


def test_table_compare_and_report_filter_by_problem_and_solver(tmp_path, capsys):
    """Item 13: --problem/--solver on table, compare and report keep only those records."""

    assert main(["table", "results/paper", "--table", "1", "--problem", "P1a,P2a", "--solver", "ipopt"]) == 0
    text = capsys.readouterr().out
    assert "P1a (M=45)" in text and "P2a (M=66)" in text and "P3a" not in text
    assert "| ipopt " in text and "snopt" not in text
    assert (
        main(
            [
                "compare",
                "results/paper",
                "results/robustness",
                "--problem",
                "P3b",
                "--solver",
                "ipopt",
                "--json",
            ]
        )
        == 0
    )
    rows = [line for line in capsys.readouterr().out.splitlines() if line.strip()]
    assert rows and all('"problem": "P3b"' in row and '"solver": "ipopt"' in row for row in rows)
    page = tmp_path / "r.md"
    args = ["report", "results/paper", "--out", str(page), "--no-figures", "--solver", "uno-filtersqp"]
    assert main(args) == 0
    assert "uno-filtersqp" in page.read_text() and "| scipy-slsqp" not in page.read_text()
    assert main(["table", "results/paper", "--solver", "ipopt-lbgfs"]) == 2  # a misspelt name: one line
    assert "keep no record" in capsys.readouterr().err
