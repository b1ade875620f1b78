"""Stable-Baselines3 trainers (TD3, SAC, PPO) with bfc's run directory, metrics and safe checkpoints."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from bfc.compiler.compile import CompiledSpec
from bfc.errors import BfcError
from bfc.store.atomic import durable_save
from bfc.store.rundir import RunDir
from bfc.train.config import TrainerSpec
from bfc.train.deadline import Deadline, DeadlineReached
from bfc.train.progress import TrainingProgress

__all__ = ["train_sb3"]


def algo_class(algo: str) -> Any:  # an SB3 algorithm class
    """The SB3 class of ``sb3.td3`` / ``sb3.sac`` / ``sb3.ppo``."""
    from stable_baselines3 import PPO, SAC, TD3

    return {"sb3.td3": TD3, "sb3.sac": SAC, "sb3.ppo": PPO}[algo]


def _make_vec_env(compiled: CompiledSpec, shaping: bool, num_envs: int, seed: int) -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv

    def factory() -> Any:
        return _metered_env(compiled, shaping)

    vec = DummyVecEnv([factory] * num_envs)
    vec.seed(seed)
    return vec


def _metered_env(compiled: CompiledSpec, shaping: bool) -> Any:
    from bfc.inject.factory import make_env
    from bfc.metrics.episode import EpisodeMetrics

    return EpisodeMetrics(make_env(compiled, shaping=shaping), compiled.barrier)


def _callback(
    run: RunDir,
    trainer: TrainerSpec,
    progress: TrainingProgress,
    compiled: CompiledSpec,
    shaping: bool,
    deadline: Deadline,
) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class BfcCallback(BaseCallback):
        """Writes episode rows, logs them to TensorBoard, checkpoints atomically, drives the progress bar.

        At the deadline it checkpoints and stops SB3's ``learn()`` (``stopped`` is then True, ``saved_step`` the
        checkpoint's step): an off-policy agent at the step it is at; an on-policy one (PPO) only between two
        rollouts, after learning from the last, so that its resume keeps to the rollout grid and the budget.
        """

        def __init__(self) -> None:
            super().__init__()
            self.accounted = time.time()  # wall time up to here is already in run.json
            self.eval_env: Any = None
            self.next_eval: int | None = None
            self.saved_step: int | None = None
            self.stopped = False
            self.on_policy = False

        def _on_training_start(self) -> None:
            from stable_baselines3.common.on_policy_algorithm import OnPolicyAlgorithm

            self.on_policy = isinstance(self.model, OnPolicyAlgorithm)
            every = trainer.eval_every
            if every is not None:
                self.next_eval = (int(self.num_timesteps) // every + 1) * every

        def periodic_eval(self) -> None:
            """Deterministic episodes of the current policy, appended to evals.jsonl (and to TensorBoard)."""
            from bfc.metrics.episode import EVAL_SEED, run_episodes

            if self.eval_env is None:
                self.eval_env = _metered_env(compiled, shaping)
            step = int(self.num_timesteps)
            rows = [{"timesteps": step, "wall_time": time.time()} | row
                    for row in run_episodes(self.model, self.eval_env, trainer.eval_episodes, EVAL_SEED)]  # fmt: skip
            run.append_evals(rows)
            for key in ("return_vanilla", "mean_velocity", "energy", "energy_abs", "length"):
                values = [r[key] for r in rows if isinstance(r.get(key), int | float) and math.isfinite(r[key])]
                if values:
                    self.logger.record(f"eval/{key}", float(np.mean(values)))
            progress.note(f"eval at {step}: return {np.mean([r['return_vanilla'] for r in rows]):.1f}")

        def _on_training_end(self) -> None:
            if self.eval_env is not None:
                self.eval_env.close()

        def account(self) -> None:
            now = time.time()
            run.add_wall_time(now - self.accounted)
            self.accounted = now

        def _on_rollout_start(self) -> None:
            if self.on_policy and deadline.reached():
                self.checkpoint()  # also where a periodic one of this step was written before the update
                self.stopped = True  # the rollout's first step (already taken) returns False

        def _on_step(self) -> bool:
            if self.stopped:
                return False  # its episode rows come after the checkpoint: a resume would drop them anyway
            rows = []
            for env_index, info in enumerate(self.locals["infos"]):
                episode = info.get("bfc_episode")
                if episode is None:
                    continue
                row = {"timesteps": int(self.num_timesteps), "env": env_index, "wall_time": time.time()} | episode
                rows.append(row)
                for key, value in episode.items():
                    if isinstance(value, float) and math.isfinite(value) or isinstance(value, int):
                        self.logger.record_mean(f"episode/{key}", value)
            if rows:
                run.append_episodes(rows)
                progress.episode(rows[-1])
            progress.advance(int(self.num_timesteps))
            if self.next_eval is not None and self.num_timesteps >= self.next_eval:
                self.periodic_eval()
                self.next_eval += trainer.eval_every
            if self.num_timesteps % trainer.checkpoint_every < self.training_env.num_envs:
                self.checkpoint()
            if not self.on_policy and deadline.reached():  # a clock read a step: nothing beside an update
                if self.saved_step != self.num_timesteps:
                    self.checkpoint()
                self.stopped = True
                return False
            return True

        def checkpoint(self) -> None:
            step = int(self.num_timesteps)
            path = run.checkpoint_path(step)
            run.unseal_checkpoint(step)
            durable_save(path, self.model.save)
            files = [path]
            if hasattr(self.model, "replay_buffer") and self.model.replay_buffer is not None:
                files.append(path.with_suffix(".buffer.pkl"))
                durable_save(files[-1], self.model.save_replay_buffer)
            run.seal_checkpoint(step, files)  # last: a resume trusts the checkpoint only with its hashes
            run.prune_checkpoints(keep=2)
            run.write_csv()
            run.update_info(timesteps_done=step, last_checkpoint=path.name, status="running")
            self.saved_step = step
            self.account()
            progress.note(f"checkpoint {path.name}")

    return BfcCallback()


def train_sb3(
    compiled: CompiledSpec,
    trainer: TrainerSpec,
    run: RunDir,
    shaping: bool,
    seed: int,
    timesteps: int,
    deadline: Deadline | None = None,
) -> Path:
    """Train (or resume) an SB3 agent into ``run``; return the final model's path.

    Raises:
        BfcError: The algorithm does not fit the env's action space.
        DeadlineReached: ``deadline`` came first; a checkpoint of the step it came at was written.
    """
    import gymnasium as gym
    import torch

    torch.set_num_threads(1)  # several runs share the cores; one thread each is fastest for small MLPs
    algo = algo_class(trainer.algo)
    env = _make_vec_env(compiled, shaping, trainer.num_envs, seed)
    if trainer.algo in {"sb3.td3", "sb3.sac"} and not isinstance(env.action_space, gym.spaces.Box):
        raise BfcError(
            f"{trainer.algo} needs continuous actions, env {compiled.resolved.env.id!r} has {env.action_space}",
            file=compiled.loaded.path,
            field="trainer.algo",
            fix="use sb3.ppo for discrete actions",
        )
    latest = run.resume_checkpoint()  # the newest intact one; corrupt newer ones are set aside with a warning
    if latest is not None:
        step, path = latest
        # SB3's own loader unpickles: only ever for --resume of one's own run (evaluation loads weights only).
        model = algo.load(path, env=env, device=trainer.device, tensorboard_log=str(run.tensorboard))
        buffer = path.with_suffix(".buffer.pkl")
        if hasattr(model, "replay_buffer") and buffer.is_file():
            model.load_replay_buffer(buffer)
        dropped = run.truncate_episodes(step)
        note = f"resumed from {path.name} ({step} steps); dropped {dropped} episode rows logged after it"
    else:
        kwargs = dict(trainer.hyperparameters)
        if trainer.algo in {"sb3.td3", "sb3.sac"}:
            # A replay buffer larger than the budget never fills: capping it changes nothing in training but
            # memory and checkpoint size (SB3 pickles the whole allocated buffer: ~300 MB at 1e6 for HalfCheetah).
            kwargs["buffer_size"] = min(int(kwargs.get("buffer_size", 1_000_000)), timesteps)
        if trainer.action_noise and trainer.algo in {"sb3.td3", "sb3.sac"}:
            from stable_baselines3.common.noise import NormalActionNoise

            n = env.action_space.shape[0]
            half_range = (env.action_space.high - env.action_space.low) / 2
            kwargs["action_noise"] = NormalActionNoise(np.zeros(n), trainer.action_noise * half_range)
        model = algo(
            "MlpPolicy",
            env,
            seed=seed,
            device=trainer.device,
            tensorboard_log=str(run.tensorboard),
            policy_kwargs=dict(trainer.policy_kwargs) or None,
            verbose=0,
            **kwargs,
        )
        step = 0
        # An attempt stopped before its first checkpoint leaves rows (and curves) of steps this one trains again.
        dropped, events = run.start_over()  # before learn(), where SB3 opens its event file
        note = "started" + (
            f"; dropped {dropped} episode rows and {events} TensorBoard event files of an attempt with no checkpoint"
            if dropped or events
            else ""
        )
    remaining = max(timesteps - int(model.num_timesteps), 0)
    progress = TrainingProgress(total=timesteps, done=int(model.num_timesteps), title=run.root.name)
    progress.note(note)
    callback = _callback(run, trainer, progress, compiled, shaping, deadline or Deadline())
    with progress:
        if remaining:
            model.learn(
                total_timesteps=remaining,
                callback=callback,
                reset_num_timesteps=False,
                tb_log_name="sb3",
                log_interval=1,
            )
    if callback.stopped:
        env.close()
        raise DeadlineReached(int(callback.saved_step or 0))
    durable_save(run.final_model, model.save)
    run.write_csv()
    run.update_info(timesteps_done=int(model.num_timesteps))
    callback.account()
    env.close()
    return run.final_model
