"""The runs of a ``bfc compare`` directory as records: status, training episodes, evals, eval summary, errors."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bfc.errors import BfcError

__all__ = ["RunRecord", "budget_of", "collect_runs", "read_compare", "read_run"]


@dataclass
class RunRecord:
    """What a report knows about one ``(variant, seed)`` run."""

    variant: str
    seed: int
    root: Path
    state: str
    """``finished`` | ``running`` | ``missing`` | ``failed``."""
    detail: str = ""
    """Finished: steps and wall time. Otherwise why it did not finish (steps done are in ``info``)."""
    info: dict[str, Any] = field(default_factory=dict)
    """run.json (empty when missing)."""
    episodes: list[dict[str, Any]] = field(default_factory=list)
    """Training episode rows."""
    eval_summary: dict[str, Any] | None = None
    """eval/summary.json, when the run was evaluated."""
    eval_note: str = ""
    """Why a finished run has no evaluation."""
    evals: list[dict[str, Any]] = field(default_factory=list)
    """Periodic-evaluation rows (evals.jsonl; empty for runs trained without ``eval_every``)."""
    exit_code: int | None = None
    """Exit code of the run's last attempt, as ``bfc compare`` recorded it (None: not recorded, e.g. still running)."""
    attempts: int | None = None
    """Attempts ``bfc compare`` made (None: not recorded)."""

    @property
    def key(self) -> str:
        """``<variant>/seed_<k>``."""
        return f"{self.variant}/seed_{self.seed}"

    @property
    def finished(self) -> bool:
        """Whether the run counts in the training statistics."""
        return self.state == "finished"

    @property
    def evaluated(self) -> bool:
        """Whether the run counts in the eval statistics."""
        return self.finished and self.eval_summary is not None


def read_compare(out_dir: Path) -> dict[str, Any]:
    """Read ``compare.json``.

    Raises:
        BfcError: Not a ``bfc compare`` directory.
    """
    path = out_dir / "compare.json"
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise BfcError(
            "not a bfc compare directory (no readable compare.json)",
            file=out_dir,
            fix="give the --out directory of `bfc compare`",
        ) from e
    if not isinstance(data, dict) or not data.get("variants") or not data.get("seeds"):
        raise BfcError("compare.json lists no variants or seeds", file=path, fix="rerun `bfc compare`")
    return data


def _log_error(root: Path) -> str | None:
    """The error of the latest attempt in ``train.log`` (after its last ``--- `` header), if it failed."""
    try:
        text = (root / "train.log").read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None
    lines = text.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("--- ")]
    last = [line for line in lines[(starts[-1] + 1 if starts else 0) :] if line.strip()]
    for line in last:
        if line.startswith("error: "):
            return line[len("error: ") :][:300]
    if any(line.startswith("Traceback (most recent call last)") for line in last):
        return last[-1].strip()[:300]
    return None


def _read_eval(root: Path, evaluate: bool) -> tuple[dict[str, Any] | None, str]:
    """A finished run's eval summary: read it, or (``evaluate``) compute it; else ``None`` and why."""
    from bfc.store.rundir import RunDir

    run = RunDir(root)
    path = run.eval_summary
    stale = run.eval_is_stale()
    if path.is_file() and not (stale and evaluate):
        try:
            return json.loads(path.read_text(encoding="utf-8")), "not of the final policy" if stale else ""
        except (OSError, ValueError):
            if not evaluate:
                return None, "unreadable eval/summary.json"
    if not evaluate:
        return None, "not evaluated (run `bfc evaluate` on it)"
    from bfc.evaluate.evaluate import evaluate_run

    try:
        return evaluate_run(root), ""
    except BfcError as e:
        return None, f"evaluation failed: {e.message}"


def _exit_note(result: dict[str, Any]) -> str:
    """``exit 3 after 2 attempts`` (+ the executor's error) from a compare.json ``results`` entry."""
    attempts = result.get("attempts")
    note = f"exit {result.get('exit_code')}" + (f" after {attempts} attempt(s)" if attempts else "")
    return note + (f" ({result['error']})" if result.get("error") else "")


def _evaluated_before_policy_was_dropped(root: Path, info: dict[str, Any]) -> bool:
    """Whether a run read as interrupted only because its final policy is gone was evaluated on that policy.

    Committed results keep evaluations, not large policies: run.json said finished and eval/summary.json
    names the final policy it evaluated.
    """
    if info.get("status_recorded") != "finished" or info.get("status") != "interrupted":
        return False
    try:
        summary = json.loads((root / "eval" / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(summary, dict) and summary.get("model") == info.get("final_model")


def read_run(
    root: Path, variant: str, seed: int, evaluate: bool = True, result: dict[str, Any] | None = None
) -> RunRecord:
    """Read one run directory (evaluating it when finished, unevaluated and ``evaluate``).

    Args:
        root: The run directory.
        variant: Its variant.
        seed: Its seed.
        evaluate: Evaluate a finished run that has no evaluation yet.
        result: Its entry in compare.json's ``results`` (``exit_code``, ``attempts``, ``error``), when recorded.
            A non-zero exit marks the run failed whatever run.json says (a killed run's run.json still says
            running), and so does a zero exit whose run.json is not finished.
    """
    from bfc.store.rundir import RunDir

    run = RunDir(root)
    code = result.get("exit_code") if result else None
    attempts = result.get("attempts") if result else None
    failed_exit = code is not None and code != 0
    if not run.exists():
        if (root / "train.log").is_file() or failed_exit:
            why = _log_error(root) or "no run.json; see train.log"
            why = f"{_exit_note(result)}: {why}" if failed_exit and result else why
            return RunRecord(variant, seed, root, "failed", why, exit_code=code, attempts=attempts)
        return RunRecord(variant, seed, root, "missing", "never started", exit_code=code, attempts=attempts)
    try:
        info = run.read_info()
    except BfcError:
        return RunRecord(variant, seed, root, "failed", "unreadable run.json", exit_code=code, attempts=attempts)
    done = int(info.get("timesteps_done") or 0)
    error = _log_error(root)
    status = info.get("status")
    kept_eval = _evaluated_before_policy_was_dropped(root, info)
    if (status == "finished" or kept_eval) and not failed_exit:
        state, detail = "finished", f"{done} steps, {float(info.get('wall_time_s') or 0):.0f} s"
        if kept_eval:
            detail += "; final policy not kept (evaluated before it was removed)"
    elif failed_exit and result:
        state, detail = "failed", f"{_exit_note(result)}: {error or f'run.json status {status}; see train.log'}"
    elif status == "failed" or error:
        state, detail = "failed", error or "run.json status failed"
    elif code == 0:
        state, detail = "failed", f"exited 0, but run.json status is {status}"
    else:
        state, detail = "running", f"run.json status {status}; no exit code recorded (still training, or killed)"
    record = RunRecord(variant, seed, root, state, detail, info, run.read_episodes(), exit_code=code, attempts=attempts)
    record.evals = run.read_evals()
    if record.finished:
        record.eval_summary, record.eval_note = _read_eval(root, evaluate)
    return record


def collect_runs(out_dir: Path, compare: dict[str, Any], evaluate: bool = True) -> list[RunRecord]:
    """Every ``(variant, seed)`` of ``compare.json``, in variant then seed order, with its recorded exit code."""
    results = compare.get("results") or {}
    return [
        read_run(out_dir / key, variant, int(seed), evaluate, results.get(key))
        for variant in compare["variants"]
        for seed in compare["seeds"]
        for key in [f"{variant}/seed_{seed}"]
    ]


def budget_of(compare: dict[str, Any], records: list[RunRecord]) -> int:
    """Env steps per run: ``--timesteps`` of the comparison, else the largest ``run.json`` budget."""
    if compare.get("timesteps"):
        return int(compare["timesteps"])
    budgets = [int(r.info["timesteps"]) for r in records if r.info.get("timesteps")]
    steps = [int(row["timesteps"]) for r in records for row in r.episodes if row.get("timesteps")]
    return max(budgets or steps or [1])
