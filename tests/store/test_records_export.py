"""`aros-bench records RUN --format csv|parquet` (issue 14): the rows of records.csv, for pandas or
arrow users; records.csv written once per sweep, not after every record; provenance.host."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import pandas as pd
import pytest
from support.cli import aros, assert_one_line_exit_2

import aros_bench.sweep.runner as sweep_module
from aros_bench.sweep.config import load_config
from aros_bench.sweep.runner import Sweep


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("run")
    config = folder / "c.toml"
    config.write_text('problems = ["P1a", "P1b"]\ndts = [0.1]\nsolvers = ["ipopt", "scipy-slsqp"]\n')
    assert aros("bench", "--config", config, "--out", folder / "out").code == 0
    return folder / "out"


def test_csv_and_parquet_exports_hold_the_rows_of_the_jsonl(run, tmp_path):
    lines = [json.loads(line) for line in (run / "records.jsonl").read_text().splitlines()]
    as_parquet = aros("records", run, "--format", "parquet", "--out", tmp_path / "r.parquet")
    as_csv = aros("records", run, "--format", "csv", "--out", tmp_path / "r.csv")
    assert as_parquet.code == 0 and as_csv.code == 0
    assert "4 records written to" in as_parquet.err + as_csv.err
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


def test_default_export_file_is_in_the_run(run):
    assert aros("records", run, "--format", "parquet").code == 0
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
    ids=["no-run", "empty-run", "xlsx", "out-a-folder", "out-its-records"],
)
def test_bad_export_input_is_one_line(run, tmp_path, args, says):
    (tmp_path / "empty").mkdir()
    names = {"NOWHERE": str(tmp_path / "nowhere"), "EMPTY": str(tmp_path / "empty"), "RUN": str(run)}
    names["RUN/records.jsonl"] = str(run / "records.jsonl")
    held = (run / "records.jsonl").read_bytes()
    refused = aros(*[names.get(a, a) for a in args])
    assert (run / "records.jsonl").read_bytes() == held
    assert_one_line_exit_2(refused, says)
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
