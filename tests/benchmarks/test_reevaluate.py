"""benchmarks/reevaluate.py: a re-evaluation is kept only when nothing but the new fields changed."""

from __future__ import annotations

import json
import stat
import sys
from pathlib import Path

import pytest

from tests.benchmarks.helpers import load_benchmark

# A stand-in for `bfc evaluate RUN`: rewrites the run's summary as its name says (add a field, move one, fail).
FAKE_BFC = """#!{python}
import json, os, sys
from pathlib import Path
run = Path(sys.argv[2])
path = run / "eval" / "summary.json"
summary = json.loads(path.read_text())
assert os.environ["OMP_NUM_THREADS"] == "1"
if run.name == "fails":
    path.write_text("half written")
    sys.exit(3)
summary["mean"]["barrier_share"] = 0.05
summary["per_episode"][0]["barrier_share"] = 0.05
summary["model_sha256"] = "ab" * 32
if run.name == "moves":
    summary["per_episode"][0]["energy"] += 1e-9
path.write_text(json.dumps(summary))
"""


def _run(root: Path, name: str, mean: dict[str, float] | None = None) -> Path:
    run = root / name
    (run / "eval").mkdir(parents=True)
    summary = {"episodes": 1, "mean": {"energy": 10.0, **(mean or {})}, "per_episode": [{"energy": 10.0}]}
    (run / "eval" / "summary.json").write_text(json.dumps(summary))
    return run


def test_only_a_reevaluation_that_adds_the_new_fields_and_moves_nothing_is_kept(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    bfc = tmp_path / "bfc"
    bfc.write_text(FAKE_BFC.format(python=sys.executable))
    bfc.chmod(bfc.stat().st_mode | stat.S_IEXEC)
    runs = tmp_path / "runs"
    kept, moves, fails = _run(runs, "kept"), _run(runs, "moves"), _run(runs, "fails")
    done = _run(runs, "done", {"barrier_share": 0.01})
    before = {r.name: (r / "eval" / "summary.json").read_text() for r in (moves, fails, done)}
    module = load_benchmark("reevaluate")
    argv = ["reevaluate.py", *map(str, (kept, moves, fails, done)), "--bfc", str(bfc), "--backup", str(tmp_path / "b")]
    monkeypatch.setattr(sys, "argv", argv)
    module.main()
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"ok {kept}: barrier_share 0.05"
    assert lines[1].startswith(f"RESTORED {moves}: exit 0, 1 values moved") and "/per_episode[0]/energy" in lines[1]
    assert lines[2].startswith(f"RESTORED {fails}: exit 3")
    assert lines[3] == f"skip {done}: has barrier_share"
    assert json.loads((kept / "eval" / "summary.json").read_text())["mean"]["barrier_share"] == 0.05
    for run in (moves, fails, done):  # put back byte for byte, or never touched
        assert (run / "eval" / "summary.json").read_text() == before[run.name]
