"""Start-up time of ``bfc`` commands against the imports they cannot do without, side by side in one run.

1. ``bfc compile specs/walkers/halfcheetah-exp.yaml --no-lock`` against ``python -c "import gymnasium, mujoco"``
   (target: ratio <= 2).
2. ``bfc inspect bounds robots/go1/go1.urdf`` against ``python -c "import lxml"`` (target: ratio <= 1.5).

Each command runs as a fresh subprocess (wall time, output discarded) in interleaved rounds, so drifting
machine load hits the contenders alike; the figure is the median round. Floors are printed for reference:
``python -c pass`` (the interpreter), ``bfc --version`` (plus typer) and the CLI floor, the imports any
``bfc`` command with an argument pays before it does anything: typer, the pydantic that typer >= 0.29
parses every option with (``typer._adapters``), and rich for the table. Not a timed test.
Run: ``python benchmarks/startup.py [--rounds N]``.

To see where the time goes: ``python -X importtime .venv/bin/bfc inspect bounds robots/go1/go1.urdf``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
BFC = str(Path(PYTHON).parent / "bfc")

COMMANDS: dict[str, list[str]] = {
    "bfc compile specs/walkers/halfcheetah-exp.yaml --no-lock": [
        BFC, "compile", str(REPO / "specs/walkers/halfcheetah-exp.yaml"), "--no-lock",
    ],
    'python -c "import gymnasium, mujoco"': [PYTHON, "-c", "import gymnasium, mujoco"],
    "bfc inspect bounds robots/go1/go1.urdf": [BFC, "inspect", "bounds", str(REPO / "robots/go1/go1.urdf")],
    'python -c "import lxml"': [PYTHON, "-c", "import lxml"],
    "python -c pass": [PYTHON, "-c", "pass"],
    "bfc --version": [BFC, "--version"],
    "CLI floor (typer, its pydantic, rich)": [PYTHON, "-c", "import typer._adapters, rich.console, rich.table"],
}  # fmt: skip
"""Label -> argv. Paths are absolute because the commands run in a scratch folder (MuJoCo writes a log there)."""

RATIOS: tuple[tuple[str, str, float], ...] = (
    ("bfc compile specs/walkers/halfcheetah-exp.yaml --no-lock", 'python -c "import gymnasium, mujoco"', 2.0),
    ("bfc inspect bounds robots/go1/go1.urdf", 'python -c "import lxml"', 1.5),
)
"""(command, baseline, target ratio)."""


def run_once(argv: list[str], cwd: Path) -> float:
    """Wall seconds of one run of ``argv``.

    Raises:
        RuntimeError: The command failed (a benchmark of a failing command measures nothing).
    """
    start = time.perf_counter()
    done = subprocess.run(argv, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, check=False)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {done.returncode}: {done.stderr.strip()[-2000:]}")
    return elapsed


def measure(rounds: int, warmup: int = 1) -> dict[str, list[float]]:
    """Seconds per run of every command, ``rounds`` interleaved rounds (alternating order) after a warm-up.

    Returns:
        Label -> one time per round.
    """
    samples: dict[str, list[float]] = {label: [] for label in COMMANDS}
    with tempfile.TemporaryDirectory(prefix="bfc-startup-") as scratch:
        cwd = Path(scratch)
        for _ in range(warmup):  # fills the OS file cache and Python's bytecode caches
            for argv in COMMANDS.values():
                run_once(argv, cwd)
        for r in range(rounds):
            order = list(COMMANDS.items()) if r % 2 == 0 else list(reversed(COMMANDS.items()))
            for label, argv in order:
                samples[label].append(run_once(argv, cwd))
    return samples


def report(samples: dict[str, list[float]]) -> list[str]:
    """The printed lines: a median/min table, then each ratio against its target."""
    median = {label: statistics.median(values) for label, values in samples.items()}
    width = max(len(label) for label in samples)
    rounds = len(next(iter(samples.values())))
    lines = [
        f"start-up, median of {rounds} interleaved runs each ({os.cpu_count()} CPUs, Python {sys.version.split()[0]})",
        f"{'command':<{width}}  {'median':>8}  {'min':>8}",
    ]
    lines += [f"{label:<{width}}  {median[label]:7.3f}s  {min(values):7.3f}s" for label, values in samples.items()]
    lines.append("")
    for command, baseline, target in RATIOS:
        ratio = median[command] / median[baseline]
        verdict = "met" if ratio <= target else "NOT met"
        lines.append(f"{command} / {baseline}: {ratio:.2f}  (target <= {target:g}: {verdict})")
    floor = median["CLI floor (typer, its pydantic, rich)"]
    inspect = median["bfc inspect bounds robots/go1/go1.urdf"]
    lines.append(
        f"for reference: CLI floor / python -c pass = {floor / median['python -c pass']:.2f}; "
        f"inspect / CLI floor = {inspect / floor:.2f}"
    )
    return lines


def main() -> None:
    """Parse ``--rounds``, measure, print."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7, help="interleaved rounds (default 7)")
    args = parser.parse_args()
    print("\n".join(report(measure(args.rounds))))


if __name__ == "__main__":
    main()
