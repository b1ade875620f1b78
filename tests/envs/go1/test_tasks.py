import math

import pytest
import torch

from bfc.envs.go1.rotations import gravity_from_roll_pitch, quat_from_roll_pitch_yaw, quat_rotate_inverse, roll_pitch
from bfc.envs.go1.tasks import Go1State, angle_task, jump_task, velocity_task

DT = 0.02


def make_state(n: int = 2, **overrides) -> Go1State:
    zeros3, zeros12 = torch.zeros(n, 3), torch.zeros(n, 12)
    values = {
        "dt": DT,
        "base_height": torch.full((n,), 0.28),
        "base_lin_vel": zeros3.clone(),
        "base_ang_vel": zeros3.clone(),
        "projected_gravity": torch.tensor([[0.0, 0.0, -1.0]]).repeat(n, 1),
        "joint_pos": zeros12.clone(),
        "joint_vel": zeros12.clone(),
        "last_joint_vel": zeros12.clone(),
        "joint_torque": zeros12.clone(),
        "actions": zeros12.clone(),
        "last_actions": zeros12.clone(),
        "commands": zeros3.clone(),
        "trunk_contact": torch.zeros(n, dtype=torch.bool),
        "feet_first_contact": torch.zeros(n, 4, dtype=torch.bool),
        "feet_air_time": torch.zeros(n, 4),
    }
    values.update(overrides)
    return Go1State(**values)


def test_perfect_velocity_tracking_gives_full_tracking_terms():
    commands = torch.tensor([[0.8, -0.3, 0.5], [-1.0, 0.2, -0.7]])
    lin = torch.cat([commands[:, :2], torch.zeros(2, 1)], dim=1)
    ang = torch.cat([torch.zeros(2, 2), commands[:, 2:]], dim=1)
    task = velocity_task()
    total, terms = task.reward(make_state(commands=commands, base_lin_vel=lin, base_ang_vel=ang))
    torch.testing.assert_close(terms["tracking_lin_vel"], torch.full((2,), DT * 1.0))
    torch.testing.assert_close(terms["tracking_ang_vel"], torch.full((2,), DT * 0.5))
    torch.testing.assert_close(total, torch.full((2,), DT * 1.5))  # every penalty is 0 in this state
    # an error of 0.5 m/s in x: exp(-0.25 / 0.25)
    lin_off = lin.clone()
    lin_off[:, 0] += 0.5
    _, terms = task.reward(make_state(commands=commands, base_lin_vel=lin_off, base_ang_vel=ang))
    torch.testing.assert_close(terms["tracking_lin_vel"], torch.full((2,), DT * math.exp(-1.0)))


def test_penalty_terms_follow_their_formulas():
    state = make_state(
        base_lin_vel=torch.tensor([[0.0, 0.0, 2.0], [0.0, 0.0, 0.0]]),
        base_ang_vel=torch.tensor([[1.0, 2.0, 0.0], [0.0, 0.0, 0.0]]),
        joint_torque=torch.full((2, 12), 3.0),
        joint_vel=torch.full((2, 12), 0.2),
        actions=torch.full((2, 12), 1.0),
        trunk_contact=torch.tensor([True, False]),
    )
    total, terms = velocity_task().reward(state)
    assert terms["lin_vel_z"][0] == pytest.approx(DT * -2.0 * 4.0)
    assert terms["ang_vel_xy"][0] == pytest.approx(DT * -0.05 * 5.0)
    assert terms["torques"][0] == pytest.approx(DT * -2e-4 * 12 * 9.0)
    assert terms["dof_acc"][0] == pytest.approx(DT * -2.5e-7 * 12 * (0.2 / DT) ** 2)
    assert terms["action_rate"][0] == pytest.approx(DT * -0.01 * 12)
    assert terms["collision"].tolist() == pytest.approx([DT * -1.0, 0.0])
    torch.testing.assert_close(total, sum(terms.values()))


def test_feet_air_time_rewards_long_steps_only_when_commanded():
    first = torch.tensor([[True, False, False, False]] * 2)
    air = torch.tensor([[0.7, 0.3, 0.0, 0.0]] * 2)
    commands = torch.tensor([[0.5, 0.0, 0.0], [0.0, 0.0, 0.3]])
    _, terms = velocity_task().reward(make_state(feet_first_contact=first, feet_air_time=air, commands=commands))
    assert terms["feet_air_time"].tolist() == pytest.approx([DT * 0.2, 0.0])


def test_angle_task_tracks_the_commanded_orientation():
    commands = torch.tensor([[0.2, -0.1, 0.0], [0.0, 0.25, 0.0]])
    gravity = gravity_from_roll_pitch(commands[:, 0], commands[:, 1])
    _, terms = angle_task().reward(make_state(commands=commands, projected_gravity=gravity))
    torch.testing.assert_close(terms["orientation_tracking"], torch.full((2,), DT * 1.0))
    torch.testing.assert_close(terms["hold_position"], torch.full((2,), DT * 0.5))
    _, level = angle_task().reward(make_state(commands=commands))
    assert (level["orientation_tracking"] < terms["orientation_tracking"]).all()
    # the target gravity is what a trunk at that roll and pitch sees
    quat = quat_from_roll_pitch_yaw(commands[:, 0], commands[:, 1], torch.tensor([0.7, -2.0]))
    torch.testing.assert_close(quat_rotate_inverse(quat, torch.tensor([[0.0, 0.0, -1.0]])), gravity)
    roll, pitch = roll_pitch(quat)
    torch.testing.assert_close(torch.stack([roll, pitch], 1), commands[:, :2])


def test_jump_task_tracks_height():
    commands = torch.tensor([[0.4, 0.0, 0.0], [0.3, 0.0, 0.0]])
    _, terms = jump_task().reward(make_state(commands=commands, base_height=commands[:, 0].clone()))
    torch.testing.assert_close(terms["height_tracking"], torch.full((2,), DT))
    _, low = jump_task().reward(make_state(commands=commands, base_height=commands[:, 0] - 0.1))
    torch.testing.assert_close(low["height_tracking"], torch.full((2,), DT * math.exp(-1.0)))
    assert "lin_vel_z" not in terms  # a jump must not be penalised for vertical speed


def test_scales_and_params_are_checked():
    task = velocity_task(reward_scales={"feet_air_time": 0.0, "orientation": -1.0})
    assert "feet_air_time" not in task.terms and task.terms["orientation"].scale == -1.0
    with pytest.raises(ValueError, match="unknown reward term"):
        velocity_task(reward_scales={"nope": 1.0})
    with pytest.raises(ValueError, match="bad params"):
        velocity_task(reward_params={"tracking_lin_vel": {"width": 1.0}})
    assert velocity_task(reward_params={"tracking_lin_vel": {"sigma": 1.0}}).terms["tracking_lin_vel"].params


def test_commands_lie_in_their_ranges():
    generator = torch.Generator().manual_seed(0)
    device = torch.device("cpu")
    velocity = velocity_task().sample_commands(2000, generator, device)
    assert velocity[:, 0].abs().max() <= 1.0 and velocity[:, 1].abs().max() <= 0.5 and velocity[:, 2].abs().max() <= 1
    norms = torch.linalg.norm(velocity[:, :2], dim=1)
    assert ((norms == 0) | (norms >= 0.2)).all() and (norms == 0).any()
    jump = jump_task(height=(0.3, 0.4)).sample_commands(500, generator, device)
    assert jump[:, 0].min() >= 0.3 and jump[:, 0].max() <= 0.4 and (jump[:, 1:] == 0).all()
    angle = angle_task().sample_commands(500, generator, device)
    assert angle[:, :2].abs().max() <= 0.3
