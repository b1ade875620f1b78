"""compare.json lists its runs in plan order, whatever order the executor finished them in."""

from __future__ import annotations

import json

from bfc.experiment import compare as compare_module
from bfc.experiment.compare import compare
from bfc.experiment.jobs import JobResult

from ..train.test_train import CARTPOLE, spec_with_trainer
from .test_sweep import TINY_TRAINER


class _BackwardsExecutor:
    """Ends every job at once, in the reverse of the order it was given them (as two parallel jobs can)."""

    backend = "local"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def describe(self):
        return {"backend": "local", "jobs": 2}

    def run(self, jobs, retries):
        for job in reversed(list(jobs)):
            yield JobResult(job.key, 0, 1)


def test_results_are_written_in_plan_order(tmp_path, monkeypatch):
    monkeypatch.setattr(compare_module, "make_executor", lambda *args, **kwargs: _BackwardsExecutor())
    spec = spec_with_trainer(tmp_path, CARTPOLE, TINY_TRAINER)
    out = tmp_path / "cmp"
    results = compare(spec, out, seeds=[0, 1], variants=["vanilla", "exp"], report=False)
    written = list(json.loads((out / "compare.json").read_text())["results"])
    assert written == list(results) == ["vanilla/seed_0", "exponential/seed_0", "vanilla/seed_1", "exponential/seed_1"]
