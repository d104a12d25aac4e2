"""`aros-bench records RUN --format csv|parquet` (issue 14): the rows of records.csv, for pandas or
arrow users; records.csv written once per sweep, not after every record; provenance.host."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import pandas as pd
import pytest

import aros_bench.sweep.runner as sweep_module
from aros_bench.cli.app import main
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    config = folder / "c.toml"
    config.write_text('problems = ["P1a", "P1b"]\ndts = [0.1]\nsolvers = ["ipopt", "scipy-slsqp"]\n')
    assert main(["bench", "--config", str(config), "--out", str(folder / "out")]) == 0
    return folder / "out"


def test_csv_and_parquet_exports_hold_the_rows_of_the_jsonl(run, tmp_path, capsys):
    lines = [json.loads(line) for line in (run / "records.jsonl").read_text().splitlines()]
    assert main(["records", str(run), "--format", "parquet", "--out", str(tmp_path / "r.parquet")]) == 0
    assert main(["records", str(run), "--format", "csv", "--out", str(tmp_path / "r.csv")]) == 0
    assert "4 records written to" in capsys.readouterr().err
    parquet, csv = pd.read_parquet(tmp_path / "r.parquet"), pd.read_csv(tmp_path / "r.csv")
    assert list(parquet.columns) == list(csv.columns) == list(pd.read_csv(run / "records.csv").columns)
    assert len(parquet) == len(csv) == len(lines) == 4
    for row, line in zip(parquet.to_dict("records"), lines, strict=True):
        assert row["solver"] == line["solver"] and row["status"] == line["status"]
        assert row["objective"] == pytest.approx(line["objective"], rel=0, abs=0)
        x = [row[f"x{i}"] for i in range(1, 12)]
        assert x == line["x"]  # x1 … x11, exactly
        assert json.loads(row["provenance"])["host"] == socket.gethostname()
    assert "x12" not in parquet.columns and "theta_f11" in parquet.columns


def test_default_export_file_is_in_the_run(run, capsys):
    assert main(["records", str(run), "--format", "parquet"]) == 0
    assert (run / "records.parquet").is_file()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["records", "NOWHERE"], "no run directory"),
        (["records", "EMPTY"], "holds no records"),
        (["records", "RUN", "--format", "xlsx"], "'xlsx' is not one of"),
        (["records", "RUN", "--out", "EMPTY"], "is a directory"),
        (["records", "RUN", "--out", "RUN/records.jsonl"], "records.jsonl is never written over"),
    ],
)
def test_bad_export_input_is_one_line(run, tmp_path, capsys, args, says):
    (tmp_path / "empty").mkdir()
    names = {"NOWHERE": str(tmp_path / "nowhere"), "EMPTY": str(tmp_path / "empty"), "RUN": str(run)}
    names["RUN/records.jsonl"] = str(run / "records.jsonl")
    held = (run / "records.jsonl").read_bytes()
    assert main([names.get(a, a) for a in args]) == 2
    assert (run / "records.jsonl").read_bytes() == held
    err = capsys.readouterr().err
    assert says in err and len(err.strip().splitlines()) == 1
    assert not list((tmp_path / "empty").iterdir())


def test_a_sweep_writes_records_csv_once_not_after_every_record(tmp_path, monkeypatch):
    written = []
    original = sweep_module.write_csv
    monkeypatch.setattr(sweep_module, "write_csv", lambda out: written.append(original(out)))
    config = tmp_path / "c.toml"
    config.write_text('problems = ["P1a", "P2a", "P3a"]\nsolvers = ["ipopt"]\n')
    Sweep(load_config(config), tmp_path / "out", 1, None, False).execute()
    assert len(written) == 1
    assert len(pd.read_csv(tmp_path / "out" / "records.csv")) == 3
