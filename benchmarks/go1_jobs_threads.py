"""Physics threads per run when several Go1 trainings share the cores: the default against one thread each.

``bfc compare --jobs 2`` on this 2-core machine runs two ``bfc train`` processes at once, and each one's
``mujoco.rollout`` takes ``min(os.cpu_count(), num_envs)`` threads by default: four physics threads on two
cores whenever both collect. For each ``--threads`` value this benchmark starts ``--jobs`` trainings of SPEC at
once (vanilla and exponential in turn, the pair ``bfc compare`` runs), each with ``env.kwargs.nthread`` set to
that value through a temporary copy of the spec (``default``: the key left out), for ``--iterations`` PPO
iterations after one of warm-up. It prints the mean PPO iteration time (rsl-rl's ``Iteration time``, collection
and update) and each setting's ratio to the default, measured side by side in one run. The physics results do
not depend on the thread count (every env is stepped on its own ``MjData``), so this is a speed knob only.

    .venv/bin/python benchmarks/go1_jobs_threads.py                     # default and 1, 2 jobs, 8 iterations, 2 rounds
    .venv/bin/python benchmarks/go1_jobs_threads.py --iterations 3      # a quicker look

Run it on an otherwise idle machine: anything else running skews the ratio. A round of 8 iterations took 3 min
on a day this machine ran 9-10 s an iteration.
"""

from __future__ import annotations

import argparse
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
BFC = str(Path(sys.executable).parent / "bfc")
VARIANTS = ("vanilla", "exponential")
ITERATION_TIME = re.compile(r"Iteration time:\s*([0-9.]+)s")


def spec_with_threads(spec: Path, threads: str, out: Path) -> Path:
    """A copy of ``spec`` in ``out`` with ``env.kwargs.nthread`` set (left out for "default").

    Robot paths are made absolute, so the copy resolves them from anywhere.
    """
    data = yaml.safe_load(spec.read_text())
    robots = data.get("robot")
    if isinstance(robots, str):
        robots = [robots]
    if robots:
        data["robot"] = [str((spec.parent / r).resolve()) for r in robots]
    kwargs = data.setdefault("env", {}).setdefault("kwargs", {})
    if threads != "default":
        kwargs["nthread"] = int(threads)
    copy = out / f"spec-{threads}.yaml"
    copy.write_text(yaml.safe_dump(data, sort_keys=False))
    return copy


def time_setting(spec: Path, threads: str, jobs: int, iterations: int, scratch: Path) -> tuple[float, float]:
    """Start ``jobs`` trainings at once; (mean iteration time after the first, in s; wall time of the batch, in s)."""
    data = yaml.safe_load(spec.read_text())
    steps_per_iteration = int(data["trainer"]["num_envs"]) * int(
        data["trainer"].get("hyperparameters", {}).get("num_steps_per_env", 24)
    )
    copy = spec_with_threads(spec, threads, scratch)
    runs = [scratch / f"run-{threads}-{k}" for k in range(jobs)]
    logs = [scratch / f"run-{threads}-{k}.log" for k in range(jobs)]
    started = time.perf_counter()
    procs = []
    for k, (run, log) in enumerate(zip(runs, logs, strict=True)):
        with log.open("w") as printed:  # the child keeps its own descriptor
            procs.append(
                subprocess.Popen(
                    [BFC, "train", str(copy), "--variant", VARIANTS[k % len(VARIANTS)], "--seed", str(k)]
                    + ["--timesteps", str(steps_per_iteration * (iterations + 1)), "--out", str(run)],
                    stdout=printed,
                    stderr=subprocess.STDOUT,
                )
            )
    for proc, log in zip(procs, logs, strict=True):
        if proc.wait() != 0:
            tail = log.read_text()[-2000:]  # the scratch directory goes with the exit
            raise SystemExit(f"bfc train failed (exit {proc.returncode}) at threads={threads}:\n{tail}")
    wall = time.perf_counter() - started
    times = []
    for log in logs:
        found = [float(t) for t in ITERATION_TIME.findall(log.read_text())]
        times += found[1:]  # the first iteration includes warm-up (compilation of the kernels, allocation)
    return statistics.mean(times), wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--spec", type=Path, default=REPO / "specs" / "go1" / "velocity-exp.yaml")
    parser.add_argument("--threads", default="default,1", help="Comma-separated nthread values; 'default' = unset.")
    parser.add_argument("--jobs", type=int, default=2, help="Trainings at once (bfc compare --jobs).")
    parser.add_argument("--iterations", type=int, default=8, help="PPO iterations timed per run, after one.")
    parser.add_argument("--rounds", type=int, default=2, help="Interleaved rounds over the settings (medians).")
    args = parser.parse_args()
    settings = list(dict.fromkeys(args.threads.split(",")))
    times: dict[str, list[float]] = {threads: [] for threads in settings}
    walls: dict[str, list[float]] = {threads: [] for threads in settings}
    with tempfile.TemporaryDirectory() as scratch:
        for round_ in range(args.rounds):  # interleaved, so a drift in the machine's speed hits every setting
            for threads in settings:
                where = Path(scratch) / f"round-{round_}"
                where.mkdir(exist_ok=True)
                mean, wall = time_setting(args.spec, threads, args.jobs, args.iterations, where)
                times[threads].append(mean)
                walls[threads].append(wall)
                print(f"round {round_}, threads={threads}: {mean:.2f} s an iteration", flush=True)
    reference = statistics.median(times[settings[0]])
    print(
        f"\n{args.jobs} trainings of {args.spec.name} at once, {args.iterations} iterations each after one, "
        f"median of {args.rounds} interleaved rounds"
    )
    print("| nthread per run | mean iteration time (s) | batch wall time (s) | ratio to the first |")
    print("|---|---|---|---|")
    for threads in settings:
        mean = statistics.median(times[threads])
        print(f"| {threads} | {mean:.2f} | {statistics.median(walls[threads]):.0f} | {mean / reference:.2f} |")


if __name__ == "__main__":
    main()
