"""Reports show paths relative to the working directory when they are inside it, else as given."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bfc.experiment.labels import compare_command_line, display_path
from bfc.experiment.report import write_report

from .test_report import make_walker_dir


def with_spec(out: Path, spec: str) -> Path:
    compare = json.loads((out / "compare.json").read_text())
    (out / "compare.json").write_text(json.dumps(compare | {"spec": spec}))
    return out


@pytest.mark.parametrize(
    ("path", "expected"),
    [
        ("/repo/specs/x.yaml", "specs/x.yaml"),
        ("/repo", "."),
        ("/repository/x.yaml", "/repository/x.yaml"),  # a sibling with the same prefix is not inside
        ("/elsewhere/x.yaml", "/elsewhere/x.yaml"),
        ("specs/x.yaml", "specs/x.yaml"),
        ("../x.yaml", "../x.yaml"),
    ],
)
def test_display_path(path: str, expected: str) -> None:
    assert display_path(path, cwd=Path("/repo")) == expected
    assert display_path(Path(path), cwd=Path("/repo")) == expected


def test_display_path_defaults_to_the_working_directory(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert display_path(tmp_path / "results" / "cp") == str(Path("results") / "cp")


def test_compare_command_shows_paths_inside_the_cwd_relative(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    compare = {"spec": str(tmp_path / "specs" / "s.yaml"), "variants": ["vanilla"], "seeds": [0], "jobs": 1}
    cmd = compare_command_line(compare, tmp_path / "results" / "cp")
    assert cmd == "bfc compare specs/s.yaml --seeds 0 --variants vanilla --jobs 1 --out results/cp"


def test_report_records_relative_paths(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    out = with_spec(make_walker_dir(tmp_path / "results" / "cmp"), str(tmp_path / "specs" / "fake.yaml"))
    report = write_report(out.resolve(), evaluate=False)  # given absolute, as `bfc report /abs/dir` would
    md = report.read_text()
    assert "bfc compare specs/fake.yaml --seeds 0-2" in md
    assert "--out results/cmp\nbfc report results/cmp\n" in md
    assert "- Spec: `specs/fake.yaml`" in md
    assert str(tmp_path) not in md
    summary = json.loads((out / "summary.json").read_text())
    assert summary["dir"] == "results/cmp" and summary["spec"] == "specs/fake.yaml"
    assert str(tmp_path) not in summary["command"]


def test_report_keeps_paths_outside_the_cwd_as_given(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    out = with_spec(make_walker_dir(tmp_path / "cmp"), "/specs/fake.yaml")
    md = write_report(out, evaluate=False).read_text()
    assert "bfc compare /specs/fake.yaml" in md and f"bfc report {out}" in md


def test_a_spec_reached_through_a_link_is_recorded_as_typed(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # results/queue.sh runs from a code snapshot whose results/ links to the checkout's: the spec and arm that
    # compare.json and sweep.json record are results/..., not the link's target on this machine.
    from bfc.experiment import compare as compare_module
    from bfc.experiment import sweep as sweep_module

    from ..train.test_train import CARTPOLE, spec_with_trainer
    from .test_compare_order import _BackwardsExecutor
    from .test_sweep import TINY_TRAINER

    elsewhere = tmp_path / "checkout" / "results"
    elsewhere.mkdir(parents=True)
    spec = spec_with_trainer(elsewhere, CARTPOLE, TINY_TRAINER)
    snapshot = tmp_path / "snapshot"
    snapshot.mkdir()
    (snapshot / "results").symlink_to(elsewhere)
    monkeypatch.chdir(snapshot)
    for module in (compare_module, sweep_module):
        monkeypatch.setattr(module, "make_executor", lambda *args, **kwargs: _BackwardsExecutor())
    typed = f"results/{spec.name}"
    compare_module.compare(typed, "results/cmp", seeds=[0], variants=["vanilla", "exponential"],
                           arms={"exponential": Path(typed)}, report=False)  # fmt: skip
    recorded = json.loads((elsewhere / "cmp" / "compare.json").read_text())
    assert recorded["spec"] == typed and recorded["arms"] == {"exponential": typed}
    sweep_module.sweep(typed, "results/sweep", ["delta.a=1"], seeds=[0])
    assert json.loads((elsewhere / "sweep" / "sweep.json").read_text())["request"]["spec"] == typed
