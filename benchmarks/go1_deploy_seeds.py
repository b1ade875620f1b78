"""Sim-to-sim deploy of every seed of a Go1 velocity comparison, and the pre-registered choice of the bundles.

For each ``COMPARE/<variant>/seed_<k>`` with a final policy: ``bfc export`` it into a scratch bundle, then
``bfc deploy go1 --backend sim --duration 10`` at forward commands of 0.5 and 1.0 m/s. Each deploy's
``summary.json`` and printed output are kept under ``OUT/<variant>/seed_<k>/vx<c>/`` (its ``log.npz`` is
deleted: the per-step log of the chosen bundles is kept with them, the others' is not worth the space).

The choice, fixed before seeing seeds 1 and 2 (results/go1/deploy-sim/README.md): among a variant's seeds
whose deploy tracks both commands within the issue's 0.15 m/s (mean |v_x - c_x| over the policy phase) with
no trip, the one with the lowest mean tracking error over the two commands. Prints a markdown table of every
seed and the choice per variant; writes both to ``OUT/seeds.md`` and ``OUT/choice.json``.

A seed whose summaries are already in ``OUT`` and newer than its final policy is not deployed again (the sim
deploy is deterministic: a rerun of seeds 0-2 reproduced every summary but its timing and scratch path);
``--redeploy`` deploys every seed.

Run: ``python benchmarks/go1_deploy_seeds.py results/go1/velocity-cpu results/go1/deploy-sim/seeds``
(about 10 s per deploy on a quiet 2-core machine).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

BFC = str(Path(sys.executable).parent / "bfc")
COMMANDS = (0.5, 1.0)
"""Forward commands (m/s) of the issue's tracking check."""
DURATION_S = 10.0
TOLERANCE = 0.15
"""Mean |v_x - c_x| (m/s) a bundle must stay within at each command."""


def deploy_seed(run: Path, out: Path, scratch: Path) -> dict[float, dict]:
    """Export ``run`` and deploy it at each command; return ``{command: summary.json}``."""
    bundle = scratch / "bundle"
    subprocess.run([BFC, "export", str(run), "-o", str(bundle)], check=True, capture_output=True, text=True)
    summaries = {}
    for command in COMMANDS:
        log = out / f"vx{command}"
        log.mkdir(parents=True, exist_ok=True)
        printed = subprocess.run(
            [BFC, "deploy", "go1", str(bundle), "--backend", "sim", "--duration", str(DURATION_S)]
            + ["--command", f"{command},0,0", "--log", str(log)],
            capture_output=True,
            text=True,
        )
        (log / "deploy.txt").write_text(printed.stdout + printed.stderr)
        if printed.returncode not in (0, 1):  # 1: the safety monitor tripped, a result like any other
            raise SystemExit(f"deploy of {run} at {command} m/s failed (exit {printed.returncode}): see {log}")
        (log / "log.npz").unlink(missing_ok=True)
        summaries[command] = json.loads((log / "summary.json").read_text())
    return summaries


def deployed_summaries(out: Path, model: Path) -> dict[float, dict] | None:
    """``{command: summary.json}`` of an earlier deploy of this seed into ``out``, or None.

    None if any summary is missing or older than the run's final ``model`` (trained again since, as ``make``
    would judge it).
    """
    paths = {command: out / f"vx{command}" / "summary.json" for command in COMMANDS}
    if not all(path.is_file() and path.stat().st_mtime >= model.stat().st_mtime for path in paths.values()):
        return None
    return {command: json.loads(path.read_text()) for command, path in paths.items()}


def qualifies(summaries: dict[float, dict]) -> bool:
    """Tracks every command within :data:`TOLERANCE` (v_x alone) and never trips."""
    return all(s["tracking_error_vx"] <= TOLERANCE and s["trip"] is None for s in summaries.values())


def table(results: dict[str, dict[int, dict[float, dict]]]) -> str:
    """Markdown: one row per (variant, seed, command)."""
    rows = [
        "| variant | seed | command (m/s) | v_x (m/s) | mean abs(v_x − c_x) | energy per step (J) "
        "| mean trunk height (m) | max abs(action) | trip |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for variant, seeds in results.items():
        for seed, summaries in seeds.items():
            for command, s in summaries.items():
                log = s["log"]
                trip = s["trip_message"] if s["trip"] else "none"
                rows.append(
                    f"| {variant} | {seed} | {command} | {s['mean_forward_velocity']:.3f} | "
                    f"{s['tracking_error_vx']:.3f} | {s['energy_per_step']:.3f} | "
                    f"{log.get('mean_base_height', float('nan')):.3f} | {log['max_abs_action']:.2f} | {trip} |"
                )
    return "\n".join(rows)


def choose(seeds: dict[int, dict[float, dict]]) -> int | None:
    """The qualifying seed with the lowest mean tracking error over the commands (None if none qualifies)."""
    scores = {
        seed: sum(s["tracking_error_vx"] for s in summaries.values()) / len(summaries)
        for seed, summaries in seeds.items()
        if qualifies(summaries)
    }
    return min(scores, key=scores.__getitem__) if scores else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("compare", type=Path, help="A bfc compare directory of Go1 velocity runs.")
    parser.add_argument("out", type=Path, help="Where each seed's deploy summaries go.")
    parser.add_argument("--redeploy", action="store_true", help="Deploy every seed, even those already in OUT.")
    args = parser.parse_args()
    results: dict[str, dict[int, dict[float, dict]]] = {}
    for final in sorted(args.compare.glob("*/seed_*/final/model.pt")):
        run = final.parents[1]
        variant, seed = run.parent.name, int(run.name.removeprefix("seed_"))
        out = args.out / variant / run.name
        summaries = None if args.redeploy else deployed_summaries(out, final)
        if summaries is None:
            with tempfile.TemporaryDirectory() as scratch:
                summaries = deploy_seed(run, out, Path(scratch))
            print(f"deployed {run}", flush=True)
        else:
            print(f"kept the earlier deploy of {run} ({out})", flush=True)
        results.setdefault(variant, {})[seed] = summaries
    choice = {variant: choose(seeds) for variant, seeds in results.items()}
    text = table(results) + "\n\nChosen bundle per variant (None: no seed qualifies): " + json.dumps(choice)
    (args.out / "seeds.md").write_text(text + "\n")
    (args.out / "choice.json").write_text(json.dumps(choice, indent=2) + "\n")
    print(text)


if __name__ == "__main__":
    main()
