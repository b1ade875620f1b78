"""``bfc compare --report-variants``: a comparison grown one variant at a time reports against the reference."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from bfc.cli import app
from bfc.errors import BfcError
from bfc.experiment.compare import compare

from ..train.test_train import CARTPOLE, spec_with_trainer
from .test_sweep import TINY_TRAINER


def test_a_compare_that_trains_one_variant_reports_over_the_runs_an_earlier_one_left(tmp_path: Path) -> None:
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "cmp"
    assert compare(spec, out, seeds=[0], variants=["vanilla"], report=False) == {"vanilla/seed_0": 0}
    # The quadratic arm alone, as results/queue.sh trains two runs side by side; the report is against vanilla.
    codes = compare(spec, out, seeds=[0], variants=["quadratic"], report_variants=["vanilla", "quad"])
    assert codes == {"quadratic/seed_0": 0}
    listed = json.loads((out / "compare.json").read_text())
    assert listed["variants"] == ["quadratic"] and listed["report_variants"] == ["vanilla", "quadratic"]
    summary = json.loads((out / "summary.json").read_text())
    assert summary["variants"] == ["vanilla", "quadratic"] and summary["reference"] == "vanilla"
    report = (out / "report.md").read_text()
    assert "Variants: vanilla, quadratic (reference: vanilla)" in report
    # The header gives the compare as it was run, and the plain `bfc report` that redraws it.
    assert "--variants quadratic --report-variants vanilla,quadratic " in report
    assert f"\nbfc report {summary['dir']}\n" in report and "(`bfc compare --report-variants`)" in report
    # A later plain `bfc report` redraws the same selection.
    result = CliRunner().invoke(app, ["report", str(out), "--no-evaluate"])
    assert result.exit_code == 0, result.output
    assert json.loads((out / "summary.json").read_text())["variants"] == ["vanilla", "quadratic"]


def test_report_variants_with_no_runs_are_refused_before_any_training(tmp_path: Path) -> None:
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "cmp"
    with pytest.raises(BfcError) as e:
        compare(spec, out, seeds=[0], variants=["quadratic"], report_variants=["vanilla", "quadratic"])
    assert e.value.field == "--report-variants" and "vanilla" in str(e.value)
    assert not out.exists()  # nothing trained, nothing written
    result = CliRunner().invoke(app, ["compare", str(spec), "--seeds", "0", "--variants", "quadratic",
                                      "--report-variants", "exponential", "--out", str(out)])  # fmt: skip
    assert result.exit_code == 2 and "--report-variants" in result.output and "Traceback" not in result.output
