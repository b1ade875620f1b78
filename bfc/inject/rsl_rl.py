"""rsl-rl ``VecEnv`` adapter for bfc's batched torch envs, with the barrier added on the env's device.

rsl-rl-lib 5.x conventions: ``get_observations()`` and ``step()`` return a ``TensorDict`` of observation
groups: ``"policy"`` (the env's observation, which the barrier reads and a deploy bundle feeds), and
``"privileged"`` where the env has ``privileged_obs()`` (ground truth a robot cannot measure, for an
asymmetric critic: ``obs_groups: {actor: [policy], critic: [policy, privileged]}``); ``extras["time_outs"]``
flags time-outs for bootstrapping;
``extras["log"]`` holds values to log, under keys containing ``"/"`` (logged as they are).

Logged per step (means over envs): ``step/reward_vanilla``, ``step/reward_barrier``, its two parts
``step/reward_barrier_gamma_h`` and ``step/reward_barrier_hdot``,
``step/reward_barrier/<name>``, ``step/h/<name>``, ``step/action_change`` (mean ``|a_t - a_{t-1}|``),
``step/violation`` (fraction of envs with a constrained entry outside its bounds), and the env's own log
(reward terms, ``energy``); per finished episode (bfc sums episodes itself, Isaac Lab style):
``episode/reward_vanilla``, ``episode/reward_barrier`` (and its two parts), ``episode/reward_barrier/<name>`` and,
where the env logs them, ``episode/energy`` and ``episode/energy_abs``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from bfc.barrier.compiled import Barrier
from bfc.envs.batched import BatchedEnv
from bfc.metrics.episode import episode_row

__all__ = ["PRIVILEGED_GROUP", "VELOCITY_KEY", "RslRlVecEnv", "run_policy_episodes"]

PRIVILEGED_GROUP = "privileged"
"""Observation group of an env's ``privileged_obs()`` (critic-only: never exported)."""

VELOCITY_KEY = "x_velocity"
"""The env log entry read as the forward velocity of episode rows (Gymnasium's walkers' ``info`` name)."""


class RslRlVecEnv(VecEnv):
    """A :class:`bfc.envs.batched.BatchedEnv` seen as an rsl-rl ``VecEnv``, reward shaped by ``barrier``.

    Args:
        env: The batched env.
        barrier: Compiled barrier over the env's observation.
        shaping: Add the barrier reward (True) or only log it (False).
        cfg: Anything the runner should see as ``env.cfg``.
        episode_sink: Called with one row per finished episode (``timesteps``, ``env``, ``length``,
            ``return_vanilla``, ``return_shaped``, ``return_barrier``, ``return_barrier/<name>``); the trainer
            writes them to the run's ``episodes.jsonl``. Only envs that finished are converted, never all.
    """

    def __init__(
        self,
        env: BatchedEnv,
        barrier: Barrier,
        shaping: bool = True,
        cfg: dict | None = None,
        episode_sink: Callable[[list[dict[str, Any]]], None] | None = None,
    ) -> None:
        barrier.check_width(int(env.num_obs), f"batched env {type(env).__name__}")
        if barrier.max_index >= env.num_obs:
            raise ValueError(f"barrier reads observation index {barrier.max_index}, env has {env.num_obs} entries")
        self.env = env
        self.barrier = barrier
        self.shaping = shaping
        self.num_envs = env.num_envs
        self.num_actions = env.num_actions
        self.max_episode_length = env.max_episode_length
        self.device = env.device
        self.cfg = cfg or {}
        self.episode_sink = episode_sink
        self.total_steps = 0
        """Env steps taken, all envs together."""
        self._obs = env.reset()
        self._privileged_fn = getattr(env, "privileged_obs", None)
        self._privileged = self._privileged_fn() if self._privileged_fn is not None else None
        n = self.num_envs
        self._lengths = torch.zeros(n, dtype=torch.long, device=self.device)
        self._prev_actions = torch.zeros(n, env.num_actions, device=self.device)
        self._logs_energy = False
        self._logs_velocity = False
        keys = ["reward_vanilla", "reward_barrier", "reward_barrier_gamma_h", "reward_barrier_hdot"]
        keys += [f"reward_barrier/{t}" for t in barrier.names]
        keys += ["energy", "energy_abs", "velocity", "violating_steps", "action_change", "action_max", "max_excess"]
        keys += ["abs_barrier", "abs_vanilla"]
        self._episode_sums = {key: torch.zeros(n, device=self.device) for key in keys}

    def _episode_rows(self, finished: torch.Tensor) -> list[dict[str, Any]]:
        """One row per finished env: ``timesteps``, ``env`` and :func:`bfc.metrics.episode.episode_row`'s fields."""
        columns = {key: value[finished].tolist() for key, value in self._episode_sums.items()}
        lengths = (self._lengths[finished] + 1).tolist()
        rows = []
        for k, env_index in enumerate(finished.tolist()):
            n = lengths[k]
            returns = {
                key.replace("reward_", "return_"): columns[key][k] for key in columns if key.startswith("reward")
            }
            returns["return_shaped"] = returns["return_vanilla"] + (returns["return_barrier"] if self.shaping else 0.0)
            row: dict[str, Any] = {"timesteps": self.total_steps, "env": env_index}
            row |= episode_row(
                length=n,
                returns=returns,
                energy=columns["energy"][k] if self._logs_energy else None,
                energy_abs=columns["energy_abs"][k] if self._logs_energy else None,
                velocity_sum=columns["velocity"][k],
                velocity_steps=n if self._logs_velocity else 0,
                action_change_sum=columns["action_change"][k],
                action_max=columns["action_max"][k],
                violating_steps=columns["violating_steps"][k],
                max_excess=columns["max_excess"][k],
                abs_barrier_sum=columns["abs_barrier"][k],
                abs_vanilla_sum=columns["abs_vanilla"][k],
            )
            rows.append(row)
        return rows

    @property
    def episode_length_buf(self) -> torch.Tensor:
        """Steps since each env's last reset. Shape: ``[N]``."""
        return self.env.episode_length_buf

    @episode_length_buf.setter
    def episode_length_buf(self, value: torch.Tensor) -> None:
        # rsl-rl randomises episode lengths at start (init_at_random_ep_len); pass it through.
        self.env.episode_length_buf = value

    @property
    def groups(self) -> tuple[str, ...]:
        """The observation groups this env hands rsl-rl."""
        return ("policy",) if self._privileged is None else ("policy", PRIVILEGED_GROUP)

    def _wrap(self, obs: torch.Tensor) -> TensorDict:
        groups = {"policy": obs}
        if self._privileged is not None:
            groups[PRIVILEGED_GROUP] = self._privileged
        return TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    def _refresh_privileged(self) -> None:
        if self._privileged_fn is not None:
            self._privileged = self._privileged_fn()

    def get_observations(self) -> TensorDict:
        """Current observations: ``"policy"`` ``[N, num_obs]``, and ``"privileged"`` ``[N, P]`` where the env has it."""
        return self._wrap(self._obs)

    def reset(self) -> TensorDict:
        """Reset every env."""
        self._obs = self.env.reset()
        self._refresh_privileged()
        for value in self._episode_sums.values():
            value.zero_()
        self._lengths.zero_()
        self._prev_actions.zero_()
        return self._wrap(self._obs)

    def step(self, actions: torch.Tensor) -> tuple[TensorDict, torch.Tensor, torch.Tensor, dict[str, Any]]:
        """Step, evaluate the barrier on the observation reached (before auto-reset), shape the reward."""
        prev = self._obs
        out = self.env.step(actions)
        barrier = self.barrier(out.final_obs, prev if self.barrier.needs_previous else None)
        vanilla = out.reward
        reward = vanilla + barrier.reward if self.shaping else vanilla
        dones = out.terminated | out.truncated

        step_values = {"reward_vanilla": vanilla, "reward_barrier": barrier.reward}
        step_values |= {"reward_barrier_gamma_h": barrier.gamma_h_total, "reward_barrier_hdot": barrier.hdot_total}
        step_values |= {f"reward_barrier/{k}": v for k, v in barrier.terms.items()}
        sums = self._episode_sums
        for key, value in step_values.items():
            sums[key] += value
        excess = self.barrier.excess(out.final_obs)
        actions = actions.to(self.device)
        change = torch.mean(torch.abs(actions - self._prev_actions), dim=-1)
        change = torch.where(self._lengths > 0, change, torch.zeros_like(change))  # no change on an episode's 1st step
        self._prev_actions = actions.clone()
        sums["abs_vanilla"] += vanilla.abs()
        sums["abs_barrier"] += barrier.reward.abs()
        sums["violating_steps"] += (excess > 0).float()
        sums["max_excess"] = torch.maximum(sums["max_excess"], excess)
        sums["action_change"] += change
        sums["action_max"] = torch.maximum(sums["action_max"], actions.abs().amax(dim=-1))
        self._logs_energy = "energy" in out.log
        self._logs_velocity = VELOCITY_KEY in out.log
        if self._logs_velocity:
            sums["velocity"] += out.log[VELOCITY_KEY]
        for key in ("energy", "energy_abs"):
            if key in out.log:
                sums[key] += out.log[key]
        log: dict[str, Any] = {f"step/{k}": v.mean() for k, v in step_values.items()}
        log |= {f"step/h/{k}": v.mean() for k, v in barrier.h.items()}
        log["step/violation"] = (excess > 0).float().mean()
        log["step/action_change"] = change.mean()
        log |= {k if "/" in k else f"env/{k}": v.mean() if v.ndim else v for k, v in out.log.items()}
        self.total_steps += self.num_envs
        finished = torch.nonzero(dones).flatten()
        if finished.numel():
            if self.episode_sink is not None:
                self.episode_sink(self._episode_rows(finished))
            for key, value in self._episode_sums.items():
                if key.startswith("reward") or (key.startswith("energy") and key in out.log):
                    log[f"episode/{key}"] = value[finished].clone()
                value[finished] = 0.0
        self._obs = out.obs
        self._refresh_privileged()  # of the state out.obs observes (after auto-reset)
        self._lengths += 1
        self._lengths[finished] = 0
        extras = {"time_outs": out.truncated, "log": log}
        return self._wrap(out.obs), reward, dones, extras


def run_policy_episodes(
    env: RslRlVecEnv,
    policy: Callable[[TensorDict], torch.Tensor],
    seed: int,
) -> list[dict[str, Any]]:
    """One episode per env of ``env`` under ``policy`` (deterministic if the policy is), all envs in parallel.

    The env is reset with ``seed`` first, so repeated calls evaluate the same starts. Its episode sink is
    borrowed for the call and given back.

    Returns:
        Each env's first episode row (as :class:`RslRlVecEnv` writes them), in env order.
    """
    rows: dict[int, dict[str, Any]] = {}

    def sink(finished: list[dict[str, Any]]) -> None:
        for row in finished:
            rows.setdefault(row["env"], row)

    own_sink, env.episode_sink = env.episode_sink, sink
    try:
        # Resets inside inference mode too: the env's tensors become inference tensors on the first call.
        with torch.inference_mode():
            env.env.reset(seed=seed)
            obs = env.reset()
            for _ in range(int(env.max_episode_length) + 1):
                obs, _, _, _ = env.step(policy(obs))
                if len(rows) == env.num_envs:
                    break
    finally:
        env.episode_sink = own_sink
    return [rows[k] for k in sorted(rows)]
