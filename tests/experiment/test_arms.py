"""``bfc compare --arm KERNEL=SPEC``: a kernel's runs from their own spec (its own delta), checked to be fair."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from bfc.cli import app
from bfc.compiler.resolve import resolve_spec
from bfc.errors import BfcError
from bfc.experiment.arms import check_arms, parse_arms
from bfc.experiment.compare import compare
from bfc.experiment.jobs import Executor, JobResult
from bfc.experiment.labels import compare_command_line
from bfc.spec.load import load_spec
from bfc.train.variants import make_variant

REPO = Path(__file__).resolve().parents[2]
EXPONENTIAL = REPO / "specs/cartpole/continuous-exponential.yaml"
QUADRATIC = REPO / "specs/cartpole/continuous-quadratic.yaml"


def _edited(tmp_path: Path, source: Path, edit) -> Path:
    raw = yaml.safe_load(source.read_text(encoding="utf-8"))
    edit(raw)
    path = tmp_path / f"edited-{source.name}"
    path.write_text(yaml.safe_dump(raw, sort_keys=False), encoding="utf-8")
    return path


def test_parse_arms_reads_kernel_equals_spec_and_refuses_the_rest() -> None:
    assert parse_arms(["quad=specs/q.yaml", "exponential = e.yaml"]) == {
        "quadratic": Path("specs/q.yaml"),
        "exponential": Path("e.yaml"),
    }
    for bad in ("quadratic", "vanilla=x.yaml", "spec=x.yaml", "quadratic="):
        with pytest.raises(BfcError, match="--arm"):
            parse_arms([bad])
    with pytest.raises(BfcError, match="twice"):
        parse_arms(["quadratic=a.yaml", "quad=b.yaml"])


def test_the_bundled_cartpole_specs_differ_only_in_their_shaping() -> None:
    arms = check_arms(load_spec(EXPONENTIAL), {"quadratic": QUADRATIC}, ["vanilla", "quad", "exponential"])
    assert arms == {"quadratic": QUADRATIC.resolve()}


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda raw: raw["trainer"].update(timesteps=5), "trainer"),
        (lambda raw: raw.update(env={"id": "bfc/CartPoleContinuous-v0", "kwargs": {"max_episode_steps": 9}}), "env"),
        (lambda raw: raw["barriers"][0].update(bounds=[[-0.4, 0.4]]), "barriers.0.bounds"),
        (lambda raw: raw["barriers"][0].update(indices=[0]), "barriers.0.indices"),
        (lambda raw: raw["barriers"][0].update(type="exponential", delta={"a": 0.01, "b": 5.0}), "barriers.0.type"),
        (lambda raw: raw["barriers"].append(copy.deepcopy(raw["barriers"][0]) | {"name": "again"}), "barriers"),
    ],
)
def test_an_arm_that_trains_more_than_another_shaping_is_refused(tmp_path: Path, edit, field: str) -> None:
    arm = _edited(tmp_path, QUADRATIC, edit)
    with pytest.raises(BfcError) as caught:
        check_arms(load_spec(EXPONENTIAL), {"quadratic": arm}, ["vanilla", "quadratic"])
    assert caught.value.field == field and Path(caught.value.file) == arm


def test_an_arm_whose_variant_is_not_compared_is_refused() -> None:
    with pytest.raises(BfcError, match="not compared"):
        check_arms(load_spec(EXPONENTIAL), {"quadratic": QUADRATIC}, ["vanilla", "exponential"])


def test_an_arm_that_matches_the_kernel_variant_trains_like_it(tmp_path: Path) -> None:
    """The quadratic variant of the exponential spec at a = 1 (results/cartpole-continuous-a1: delta.a kept) and
    the quadratic spec train the same: so those runs resume as the quadratic arm of the comparison at a = 0.01."""
    at_a1 = _edited(tmp_path, EXPONENTIAL, lambda raw: raw["barriers"][0]["delta"].update(a=1.0))
    swapped = make_variant(load_spec(at_a1), "quadratic").loaded
    own = make_variant(load_spec(QUADRATIC), "quadratic").loaded
    assert swapped.spec.barriers[0].delta == own.spec.barriers[0].delta  # the premise: both at a = 1
    assert resolve_spec(swapped).trains_like(resolve_spec(own))
    today = make_variant(load_spec(EXPONENTIAL), "quadratic").loaded  # a = 0.01 now: another training
    assert not resolve_spec(today).trains_like(resolve_spec(own))


class _RecordingExecutor(Executor):
    """Trains nothing: records every job's command."""

    backend = "local"

    def __init__(self) -> None:
        self.commands: dict[str, list[str]] = {}

    def describe(self) -> dict:
        return {"backend": "local", "jobs": 1}

    def run(self, jobs, retries=0):
        for job in jobs:
            self.commands[job.key] = job.command
            yield JobResult(job.key, 0, 1)


def test_compare_trains_the_arm_from_its_spec_and_records_it(tmp_path: Path, monkeypatch) -> None:
    import bfc.experiment.compare as module

    executor = _RecordingExecutor()
    monkeypatch.setattr(module, "make_executor", lambda *args, **kwargs: executor)
    out = tmp_path / "cmp"
    compare(EXPONENTIAL, out, [0], ["vanilla", "quadratic", "exponential"], report=False,
            arms={"quadratic": QUADRATIC})  # fmt: skip

    def spec_and_variant(key: str) -> tuple[str, str]:
        cmd = executor.commands[key]
        return cmd[cmd.index("train") + 1], cmd[cmd.index("--variant") + 1]

    assert spec_and_variant("quadratic/seed_0") == (str(QUADRATIC.resolve()), "quadratic")
    assert spec_and_variant("exponential/seed_0") == (str(EXPONENTIAL.resolve()), "exponential")
    assert spec_and_variant("vanilla/seed_0") == (str(EXPONENTIAL.resolve()), "vanilla")
    recorded = json.loads((out / "compare.json").read_text(encoding="utf-8"))
    assert Path(recorded["arms"]["quadratic"]).resolve() == QUADRATIC.resolve()
    assert "--arm quadratic=" in compare_command_line(recorded, out) and "continuous-quadratic.yaml" in (
        compare_command_line(recorded, out)
    )


def test_the_cli_refuses_an_unfair_arm_with_exit_2_before_writing(tmp_path: Path) -> None:
    arm = _edited(tmp_path, QUADRATIC, lambda raw: raw["trainer"].update(timesteps=5))
    out = tmp_path / "never-written"
    for extra in ([], ["--pending"]):
        result = CliRunner().invoke(app, ["compare", str(EXPONENTIAL), "--seeds", "0", "--out", str(out),
                                          "--arm", f"quadratic={arm}", *extra])  # fmt: skip
        assert result.exit_code == 2 and "trainer" in result.output and not out.exists()
