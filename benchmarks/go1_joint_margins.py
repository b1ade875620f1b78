"""Where a Go1 policy holds its joints relative to the barrier's bounds, at each fixed tracking command.

For each run (a ``bfc compare`` seed directory of a Go1 task), the run's own tracking protocol (the commands
``bfc evaluate`` measures energy at: 0.33 and 0.38 m on the jump task) is rolled out with the final policy,
deterministically, one env per command, the same settle and measuring windows. Per joint it reports the mean
position over the measured window as a fraction of the barrier's bound range (0 = the lower bound, 1 = the
upper; below 0 or above 1 is outside) and the fraction of steps outside, and per command the energy per step.
It is the diagnosis behind README's jump paragraph: which joints vanilla holds outside the bounds, and where
the shaped policy holds them instead.

Run: ``python benchmarks/go1_joint_margins.py results/go1/jump/{vanilla,exponential}/seed_{0,1}``
(about 20 s per run on a quiet 2-core machine). Prints a markdown table; nothing is written.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import torch

from bfc.compiler.compile import compile_barrier
from bfc.compiler.lock import read_lock
from bfc.envs.registry import batched_env_factory, make_eval_batched_env
from bfc.evaluate.batched import load_rsl_rl_policy, quiet_into
from bfc.evaluate.tracking import TrackingProtocol, run_tracking
from bfc.inject.rsl_rl import RslRlVecEnv
from bfc.store.rundir import RunDir

EVAL_SEED = 10_000
"""``bfc evaluate``'s default seed (eval/summary.json's ``seed``): with it, the energies match its tracking rows."""


Margins = tuple[TrackingProtocol, list[str], torch.Tensor, torch.Tensor]
"""What :func:`joint_positions` returns."""


def joint_positions(run_dir: Path, seed: int = EVAL_SEED) -> Margins:
    """Roll out a run's tracking protocol; return it, the joint names, positions and energy per step.

    It is :func:`bfc.evaluate.tracking.run_tracking` itself, as ``bfc evaluate`` runs it, with an observer that
    records where the joints sit in the barrier's bound range on every measured step.

    Returns:
        The protocol, the constrained entries' names ``[D]``, each command's measured positions as a
        fraction of the bound range ``[C, T, D]`` and its energy per step ``[C]`` (C commands, T steps).
    """
    run = RunDir(run_dir)
    info, resolved = run.read_info(), read_lock(run.lock)
    barrier = compile_barrier(resolved)
    (term,) = barrier.terms  # the Go1 specs have one term over the 12 joints
    protocol = TrackingProtocol(**batched_env_factory(resolved.env.id).bfc_tracking_protocol)
    n = len(protocol.commands)
    env = make_eval_batched_env(resolved.env, num_envs=n, episode_length_s=protocol.episode_length_s)
    with quiet_into(Path("/dev/null")):
        policy = load_rsl_rl_policy(info, RslRlVecEnv(env, barrier, shaping=bool(info["shaping"])), run.rsl_rl_policy())
    positions: list[torch.Tensor] = []

    def record(measuring: torch.Tensor, out: Any) -> None:
        if measuring.all():
            positions.append(barrier.range_fraction(out.final_obs)[term.name])

    try:
        rows = run_tracking(env, barrier, policy, protocol, seed, observe=record)
    finally:
        env.close()
    if any(row["fell"] for row in rows):  # a fallen env would leave steps out of one command and not the others
        raise SystemExit(f"{run_dir}: an env fell during the protocol; its positions would not cover the window")
    energy = torch.tensor([row["energy_abs_per_step"] for row in rows])
    return protocol, list(term.entry_names), torch.stack(positions, dim=1), energy


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="run directories (<compare>/<variant>/seed_<k>)")
    parser.add_argument("--seed", type=int, default=EVAL_SEED, help="reset seed (default: bfc evaluate's)")
    args = parser.parse_args(argv)
    header = ("run", "command", "energy per step (J)", "joints outside on any step",
              "per joint: mean position in the bound range (steps outside)")  # fmt: skip
    print("| " + " | ".join(header) + " |")
    print("|---|---|---|---|---|")
    for run_dir in args.runs:
        protocol, names, pos, energy = joint_positions(run_dir, args.seed)
        outside = (pos < 0) | (pos > 1)  # [C, T, D]
        for k, command in enumerate(protocol.commands):
            joints = ", ".join(
                f"{name} {float(pos[k, :, j].mean()):.2f} ({float(outside[k, :, j].float().mean()):.2f})"
                for j, name in enumerate(names)
            )
            any_outside = float(outside[k].any(dim=1).float().mean())
            label = f"{run_dir.parent.name}/{run_dir.name}"
            print(f"| {label} | {command[0]:g} | {float(energy[k]):.3f} | {any_outside:.2f} | {joints} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
