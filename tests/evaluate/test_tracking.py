"""The tracking protocol: fixed commands on the Go1 envs, the tracked quantities, windows and accounting."""

import math

import pytest
import torch

from bfc.envs.batched import BatchedStep
from bfc.envs.go1.env import Go1AngleEnv, Go1JumpEnv, Go1VelocityEnv
from bfc.evaluate.tracking import QUANTITIES, TrackingProtocol, run_tracking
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


@pytest.mark.parametrize("env_class", [Go1VelocityEnv, Go1AngleEnv, Go1JumpEnv])
def test_each_go1_task_publishes_a_protocol_inside_its_training_commands(env_class):
    protocol = TrackingProtocol(**env_class.bfc_tracking_protocol)
    env = env_class(num_envs=len(protocol.commands), domain_rand=False)
    for command in protocol.commands:
        assert all(lo <= c <= hi for c, (lo, hi) in zip(command, env.task.command_ranges, strict=True))
    env.reset(seed=0)
    quantity = QUANTITIES[protocol.quantity]
    assert quantity.measure(env).shape == (env.num_envs, len(protocol.commands[0][quantity.command_slice]))
    env.close()


def test_attitude_and_height_read_the_trunk_pose():
    env = Go1AngleEnv(num_envs=1, domain_rand=False)
    env.reset(seed=0)
    roll_pitch, height = env.base_roll_pitch(), env.base_height()
    assert roll_pitch.shape == (1, 2) and roll_pitch.abs().max() < 0.05  # the reset pose is level
    qpos, _ = env._state()
    assert height.shape == (1,) and float(height[0]) == pytest.approx(float(qpos[0, 2]))
    assert 0.2 < float(height[0]) < 0.45
    env.close()


def test_an_unknown_quantity_is_refused():
    with pytest.raises(ValueError, match="unknown tracked quantity"):
        TrackingProtocol(quantity="speed")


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


def test_the_observer_sees_exactly_the_measured_steps():
    protocol = TrackingProtocol(commands=((0.5, 0.0, 0.0), (0.5, 0.0, 0.0)), settle_s=0.1, duration_s=0.2)
    seen = []
    walk, fall = run_tracking(_ScriptedEnv(fall_at=9), _NoBarrier(), _policy, protocol,
                              observe=lambda measuring, out: seen.append(measuring.clone()))  # fmt: skip
    measured = torch.stack(seen)  # [steps, N]
    assert measured.shape == (15, 2)  # every step of the settling and measuring windows
    assert measured.sum(dim=0).tolist() == [walk["steps"], fall["steps"]]  # the rows' steps, no more, no fewer


class _TiltingEnv(_ScriptedEnv):
    """Env 0 holds roll 0.2 and pitch 0 exactly; env 1 leans 0.1 rad too far in pitch."""

    def base_roll_pitch(self):
        return torch.tensor([[0.2, 0.0], [0.2, 0.1]])


def test_attitude_tracking_measures_the_roll_pitch_error():
    protocol = TrackingProtocol(commands=((0.2, 0.0, 0.0), (0.2, 0.0, 0.0)), quantity="attitude", settle_s=0.1,
                                duration_s=0.2, tolerance=0.05)  # fmt: skip
    level, leaning = run_tracking(_TiltingEnv(fall_at=100), _NoBarrier(), _policy, protocol)
    assert level["tracked"] == pytest.approx([0.2, 0.0]) and level["matched_error"] == pytest.approx(0.0)
    assert leaning["matched_error"] == pytest.approx(0.1) and not leaning["tracks"] and level["tracks"]
    assert "tracking_error_vx" not in level  # velocity-only fields are absent, not misleading
    assert level["mean_forward_velocity"] == pytest.approx(0.2)  # the scripted body still moves: drift shows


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
    # Rows written before matched_error existed are velocity rows: their tracking_error_vx stands in.
    assert exp["commands"]["0.5,0,0"]["matched_error"] == pytest.approx(0.05)
    assert out["quantity"] == "forward_velocity" and out["unit"] == "m/s"
