"""The report writes its sections' figures, data, summary and markdown; the CLI runs it."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from hybrid5.kinematics import DesignError, InvalidInputError
from hybrid5.studies.cli import app
from hybrid5.studies.report import SECTIONS, ReportConfig, run_report, write_report


def test_report_sections_write_files(tmp_path):
    report = run_report(ReportConfig(quick=True), only=("simplified",))
    path = write_report(report, tmp_path)
    text = path.read_text()
    assert "## Simplified vs exact dynamics" in text
    assert (tmp_path / "dynamics_simplified.png").stat().st_size > 10_000
    assert (tmp_path / "dynamics_simplified.nc").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert len(summary["sections"]["simplified"]["numbers"]["peak_error_percent"]) == 5


def test_report_rejects_bad_config():
    with pytest.raises(DesignError):
        ReportConfig(design="no-such-design")
    with pytest.raises(InvalidInputError, match=r"unknown report section"):
        run_report(ReportConfig(quick=True), only=("nope",))
    assert "paper" in SECTIONS


def test_report_cli(tmp_path):
    runner = CliRunner()
    done = runner.invoke(app, ["report", "--quick", "--only", "simplified", "--out", str(tmp_path)])
    assert done.exit_code == 0, done.output
    assert (tmp_path / "report.md").exists()
    bad = runner.invoke(app, ["report", "--only", "nope", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 2
    assert not (tmp_path / "x").exists()
