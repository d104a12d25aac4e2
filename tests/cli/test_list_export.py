import json

from click.testing import CliRunner
from support.paper import PAPER_M

from aros_bench.cli.app import cli

THETA_F_DEG = "0,0,0,0,0,0,0,0,70.945236464,70.945236464,70.945236464"


def test_list_problems_json_reproduces_paper_m():
    result = CliRunner().invoke(cli, ["list", "problems", "--json"])
    assert result.exit_code == 0, result.output
    rows = [json.loads(line) for line in result.output.splitlines()]
    assert {(r["scene"], r["dt"]): r["M"] for r in rows} == PAPER_M
    assert all(set(r) == {"problem", "part", "scene", "dt", "n_vars", "M"} for r in rows)
    assert sum(r["part"] == "b" for r in rows) == 12


def _nl_header(path):
    lines = path.read_text().splitlines()
    n_vars, n_rows = (int(v) for v in lines[1].split()[:2])
    return n_vars, n_rows


def test_export_nl_header_counts(tmp_path):
    out = tmp_path / "p2a.nl"
    result = CliRunner().invoke(cli, ["export", "--problem", "P2a", "--format", "nl", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert _nl_header(out) == (7, 66)
    assert (tmp_path / "p2a.row").read_text().splitlines()[0] == "position[x]"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]
