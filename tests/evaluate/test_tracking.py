"""The velocity-tracking protocol: fixed commands on the Go1 env, its windows and its accounting."""

import math

import pytest
import torch

from bfc.envs.batched import BatchedStep
from bfc.envs.go1.env import Go1VelocityEnv
from bfc.evaluate.tracking import TrackingProtocol, run_tracking
from bfc.experiment.paper_metrics import matched_tracking
from bfc.experiment.statistics import bootstrap_rng


def test_fixed_commands_hold_through_resets_and_resampling():
    env = Go1VelocityEnv(num_envs=2, domain_rand=False, resample_time_s=0.04)
    env.fix_commands(torch.tensor([0.5, 0.0, 0.1]))
    obs = env.reset(seed=3)
    assert torch.allclose(obs[:, 6:9], torch.tensor([[0.5, 0.0, 0.1]] * 2))
    for _ in range(4):  # past two resampling periods
        out = env.step(torch.zeros(2, 12))
    assert torch.allclose(out.obs[:, 6:9], torch.tensor([[0.5, 0.0, 0.1]] * 2))
    env.fix_commands(None)
    env.reset(seed=3)
    assert not torch.allclose(env.commands, torch.tensor([[0.5, 0.0, 0.1]] * 2))
    env.close()


def test_base_lin_vel_is_the_body_frame_velocity():
    env = Go1VelocityEnv(num_envs=1, domain_rand=False)
    env.reset(seed=0)
    assert env.base_lin_vel().shape == (1, 3)
    env.close()


class _ScriptedEnv:
    """Two envs: env 0 walks at exactly its command, env 1 walks at 0.3 m/s and falls at step ``fall_at``."""

    num_envs, num_actions, dt, device = 2, 1, 0.02, torch.device("cpu")

    def __init__(self, fall_at: int) -> None:
        self.fall_at, self.t = fall_at, 0
        self.commands = torch.zeros(2, 3)

    def fix_commands(self, commands):
        if commands is not None:
            self.commands = torch.as_tensor(commands).expand(2, 3).clone()

    def reset(self, seed=None):
        return torch.zeros(2, 2)

    def base_lin_vel(self):
        return torch.tensor([[float(self.commands[0, 0]), 0.0, 0.0], [0.3, 0.0, 0.0]])

    def step(self, actions):
        self.t += 1
        terminated = torch.tensor([False, self.t == self.fall_at])
        obs = torch.zeros(2, 2)
        return BatchedStep(obs, torch.zeros(2), terminated, torch.zeros(2, dtype=torch.bool), obs,
                           {"energy_abs": torch.tensor([2.0, 5.0])})  # fmt: skip


class _NoBarrier:
    def excess(self, obs):
        return torch.zeros(obs.shape[0])


def _policy(obs):
    return torch.ones(obs["policy"].shape[0], 1)


def test_tracking_rows_measure_after_settling_and_stop_at_a_fall():
    protocol = TrackingProtocol(commands=((0.5, 0.0, 0.0), (0.5, 0.0, 0.0)), settle_s=0.1, duration_s=0.2)
    walk, fall = run_tracking(_ScriptedEnv(fall_at=9), _NoBarrier(), _policy, protocol)
    assert walk["steps"] == 10 and not walk["fell"] and walk["tracks"]  # 5 settling steps, then 10 measured
    assert walk["tracking_error_vx"] == pytest.approx(0.0) and walk["energy_abs_per_step"] == pytest.approx(2.0)
    assert walk["energy_per_meter"] == pytest.approx(10 * 2.0 / (10 * 0.5 * 0.02))
    assert walk["action_change"] == pytest.approx(0.0)  # the constant action changes only on the first step
    assert fall["fell"] and not fall["tracks"] and fall["steps"] == 3  # steps 6-8; the fall step is not measured
    assert fall["tracking_error_vx"] == pytest.approx(0.2)


def test_a_fall_while_settling_is_a_fall():
    protocol = TrackingProtocol(commands=((0.3, 0.0, 0.0), (0.3, 0.0, 0.0)), settle_s=0.1, duration_s=0.2)
    _, fall = run_tracking(_ScriptedEnv(fall_at=2), _NoBarrier(), _policy, protocol)
    assert fall["fell"] and fall["steps"] == 0 and not fall["tracks"]


def _section(energy_by_command: dict[float, float | None]) -> dict:
    """A run's tracking section; ``None`` energy marks a command the run does not track."""
    rows = [{"command": [vx, 0.0, 0.0], "tracks": e is not None, "fell": False, "energy_abs_per_step": e or 9.0,
             "mean_forward_velocity": vx, "tracking_error_vx": 0.05, "action_change": 0.1, "action_max": 1.0,
             "violation_fraction": 0.0, "energy_per_meter": None} for vx, e in energy_by_command.items()]  # fmt: skip
    return {"tolerance": 0.15, "rows": rows}


def test_matched_tracking_compares_only_the_runs_that_track():
    tracking = {
        "vanilla": [_section({0.5: 1.0, 1.0: 2.0}), _section({0.5: 1.0, 1.0: None})],
        "exponential": [_section({0.5: 0.8, 1.0: None}), _section({0.5: 0.8, 1.0: None})],
    }
    out = matched_tracking(tracking, "vanilla", bootstrap_rng)
    exp = out["variants"]["exponential"]
    assert exp["commands"]["0.5,0,0"]["tracking"] == 2 and exp["commands"]["1,0,0"]["tracking"] == 0
    assert exp["commands"]["0.5,0,0"]["relative_energy"]["mean"] == pytest.approx(0.8)
    assert math.isnan(exp["commands"]["1,0,0"]["relative_energy"]["mean"])
    assert exp["relative"]["mean"] == pytest.approx(0.8) and exp["relative"]["commands"] == ["0.5,0,0"]
    assert out["variants"]["vanilla"]["commands"]["1,0,0"]["energy_abs_per_step"] == pytest.approx(2.0)
