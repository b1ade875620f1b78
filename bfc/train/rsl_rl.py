"""rsl-rl PPO training of a batched bfc env, with bfc's run directory and safe checkpoints.

rsl-rl's own runner trains; bfc adds what it lacks (STYLE.md): checkpoints written atomically and
loaded with ``torch.load(weights_only=True)``, the config handed over as a deep copy (the runner
consumes it), and every finished episode's barrier terms in ``episodes.jsonl``.
"""

from __future__ import annotations

import copy
import os
import time
from pathlib import Path
from typing import Any

from bfc import __version__
from bfc.compiler.compile import CompiledSpec
from bfc.train.config import TrainerSpec
from bfc.train.rundir import RunDir

__all__ = ["DEFAULT_RSL_RL_CFG", "rsl_rl_config", "train_rsl_rl"]

DEFAULT_RSL_RL_CFG: dict[str, Any] = {
    # legged_gym / Isaac Lab rough-terrain PPO defaults (rsl-rl 5.x layout).
    "num_steps_per_env": 24,
    "save_interval": 10**9,  # bfc writes the checkpoints itself
    "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
    "actor": {
        "class_name": "MLPModel",
        "hidden_dims": [512, 256, 128],
        "activation": "elu",
        "obs_normalization": True,
        "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": 1.0},
    },
    "critic": {
        "class_name": "MLPModel",
        "hidden_dims": [512, 256, 128],
        "activation": "elu",
        "obs_normalization": True,
    },
    "algorithm": {
        "class_name": "PPO",
        "num_learning_epochs": 5,
        "num_mini_batches": 4,
        "clip_param": 0.2,
        "gamma": 0.99,
        "lam": 0.95,
        "value_loss_coef": 1.0,
        "entropy_coef": 0.01,
        "learning_rate": 1.0e-3,
        "max_grad_norm": 1.0,
        "schedule": "adaptive",
        "desired_kl": 0.01,
    },
}


def _merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    for key, value in override.items():
        merged[key] = (
            _merge(merged[key], value) if isinstance(value, dict) and isinstance(merged.get(key), dict) else value
        )
    return merged


def rsl_rl_config(trainer: TrainerSpec) -> dict[str, Any]:
    """The rsl-rl train config: :data:`DEFAULT_RSL_RL_CFG` deep-merged with the spec's hyperparameters."""
    return _merge(DEFAULT_RSL_RL_CFG, dict(trainer.hyperparameters))


def _save_checkpoint(runner: Any, path: Path, extra: dict[str, Any]) -> None:  # noqa: ANN401 - OnPolicyRunner
    import torch

    state = runner.alg.save() | {"iter": runner.current_learning_iteration} | extra
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)


def train_rsl_rl(
    compiled: CompiledSpec, trainer: TrainerSpec, run: RunDir, shaping: bool, seed: int, timesteps: int
) -> Path:
    """Train (or resume) rsl-rl PPO into ``run``; return the final checkpoint's path."""
    import torch
    from rsl_rl.runners import OnPolicyRunner

    from bfc.inject.factory import make_rsl_rl_env

    torch.manual_seed(seed)
    if trainer.device == "cpu":
        torch.set_num_threads(1)  # runs share the cores with each other and with the physics threads
    cfg = rsl_rl_config(trainer)
    steps_per_iteration = trainer.num_envs * cfg["num_steps_per_env"]
    iterations = max(1, -(-timesteps // steps_per_iteration))
    every = max(1, trainer.checkpoint_every // steps_per_iteration)

    def sink(rows: list[dict[str, Any]]) -> None:
        now = time.time()
        run.append_episodes([row | {"wall_time": now} for row in rows])

    class Runner(OnPolicyRunner):
        """rsl-rl's runner, minus its own checkpoint files (torch.save straight to the final path)."""

        def save(self, path: str, infos: dict | None = None) -> None:
            """Do nothing: bfc writes checkpoints itself, atomically, into checkpoints/."""

    env = make_rsl_rl_env(compiled, shaping=shaping, num_envs=trainer.num_envs, device=trainer.device)
    env.episode_sink = sink
    runner = Runner(env, copy.deepcopy(cfg), log_dir=str(run.tensorboard), device=trainer.device)
    extra = {"bfc_version": __version__, "spec_hash": compiled.resolved.content_hash()}
    done = 0  # completed iterations; rsl-rl leaves current_learning_iteration at the last index, not the count
    latest = run.latest_checkpoint()
    if latest is not None:
        step, path = latest
        state = torch.load(path, weights_only=True, map_location=trainer.device)
        runner.alg.load(state, None, True)
        done = int(state["iterations_done"])
        env.total_steps = step
        run.truncate_episodes(step)
    accounted = time.time()
    while done < iterations:
        chunk = min(every, iterations - done)
        runner.current_learning_iteration = done
        runner.learn(chunk, init_at_random_ep_len=done == 0)
        done += chunk
        step = done * steps_per_iteration
        state = extra | {"timesteps": step, "iterations_done": done}
        _save_checkpoint(runner, run.checkpoint_path(step, suffix=".pt"), state)
        run.prune_checkpoints(keep=2)
        run.write_csv()
        run.update_info(timesteps_done=step, status="running")
        run.add_wall_time(time.time() - accounted)
        accounted = time.time()
    final = run.root / "final" / "model.pt"
    _save_checkpoint(runner, final, extra | {"timesteps": done * steps_per_iteration, "iterations_done": done})
    run.write_csv()
    run.add_wall_time(time.time() - accounted)
    return final
