import math

import gymnasium as gym
import numpy as np
import pytest

import bfc
from bfc.metrics.energy import CartPoleEnergy, MujocoEnergy, energy_meter_for
from bfc.metrics.episode import EpisodeMetrics
from bfc.metrics.formulas import action_smoothness, actuation_coefficient, bound_violations, timesteps_to_reach

from ..conftest import SPECS


def test_actuation_coefficient():
    assert actuation_coefficient(12.0, 2.0) == 3.0
    assert actuation_coefficient(-12.0, -2.0) == -3.0
    assert math.isnan(actuation_coefficient(1.0, 0.0))


def test_action_smoothness_on_a_scripted_sequence():
    actions = np.array([[0.0, 1.0], [0.5, 1.0], [0.5, -1.0]])
    # |diffs| = [[0.5, 0], [0, 2]] -> mean 0.625; max |a| = 1.
    assert action_smoothness(actions) == (0.625, 1.0)
    assert action_smoothness(np.array([1, 0, 1])) == (1.0, 1.0)
    assert action_smoothness(np.zeros((1, 3))) == (0.0, 0.0)


def test_bound_violations_on_a_scripted_trajectory():
    states = np.array([[0.0, 0.0], [1.5, 0.0], [0.0, -2.5], [0.2, 0.1]])
    fraction, excess = bound_violations(states, np.array([-1.0, -2.0]), np.array([1.0, 2.0]))
    assert fraction == 0.5 and excess == pytest.approx(0.5)
    assert bound_violations(np.zeros((0, 2)), np.zeros(2), np.ones(2)) == (0.0, 0.0)


def test_timesteps_to_reach():
    assert timesteps_to_reach(np.array([10, 20, 30]), np.array([1.0, 3.0, 2.0]), 2.5) == 20
    assert math.isnan(timesteps_to_reach(np.array([10, 20]), np.array([1.0, 1.0]), 2.0))


def test_mujoco_energy_is_displacement_times_actuator_torque():
    env = gym.make("HalfCheetah-v5")
    env.reset(seed=0)
    meter = energy_meter_for(env)
    assert isinstance(meter, MujocoEnergy)
    data = env.unwrapped.data
    meter.before()
    q0 = data.qpos[3:9].copy()  # bthigh..ffoot: qpos addresses 3..8, dof addresses 3..8
    action = np.array([1.0, -1.0, 0.5, 0.0, 0.3, -0.2], dtype=np.float32)
    env.step(action)
    gear = env.unwrapped.model.actuator_gear[:, 0]
    expected = (data.qpos[3:9] - q0) * (gear * action)  # motor actuators: tau = gear * ctrl
    work, work_abs = meter.after(action)
    assert work == pytest.approx(float(expected.sum()), rel=1e-5)
    assert work_abs == pytest.approx(float(np.abs(expected).sum()), rel=1e-5)


def test_cartpole_energy_pairs_the_force_with_the_motion_it_causes():
    # Hand-computed: cart at rest moving at 0.5 m/s, pole upright and still, push +10 N for one 0.02 s step.
    # Gymnasium's equations: temp = F / m_total; theta_acc = -temp / (l (4/3 - m_pole / m_total));
    # x_acc = temp - m_pole l theta_acc / m_total; xdot' = xdot + tau x_acc.
    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    env.unwrapped.state = np.array([0.0, 0.5, 0.0, 0.0])
    meter = energy_meter_for(env)
    assert isinstance(meter, CartPoleEnergy)
    meter.before()
    env.step(1)
    work, work_abs = meter.after(1)
    temp = 10.0 / 1.1
    theta_acc = -temp / (0.5 * (4.0 / 3.0 - 0.1 / 1.1))
    x_acc = temp - 0.05 * theta_acc / 1.1
    xdot_next = 0.5 + 0.02 * x_acc  # 0.69512...
    assert xdot_next == pytest.approx(0.695122, abs=1e-6)
    assert work == pytest.approx(10.0 * xdot_next * 0.02)  # 0.139 J; sum F dx would say 10 * 0.5 * 0.02 = 0.1 J
    assert work_abs == pytest.approx(abs(work))


def test_episode_metrics_sum_the_info_terms_and_report_at_the_end():
    shaped = bfc.make_env(SPECS / "cartpole/quadratic.yaml")
    env = EpisodeMetrics(shaped, shaped.barrier)
    env.reset(seed=1)
    totals = {"shaped": 0.0, "vanilla": 0.0, "barrier": 0.0, "abs_vanilla": 0.0, "abs_barrier": 0.0}
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(steps % 2)
        steps += 1
        totals["shaped"] += reward
        totals["vanilla"] += info["reward_vanilla"]
        totals["barrier"] += info["reward_barrier"]
        totals["abs_vanilla"] += abs(info["reward_vanilla"])
        totals["abs_barrier"] += abs(info["reward_barrier"])
        if terminated or truncated:
            break
    row = info["bfc_episode"]
    assert row["length"] == steps
    assert row["return_shaped"] == pytest.approx(totals["shaped"])
    assert row["return_vanilla"] == pytest.approx(totals["vanilla"])
    assert row["return_barrier/pole_angle"] == pytest.approx(totals["barrier"])
    assert row["barrier_share"] == pytest.approx(totals["abs_barrier"] / totals["abs_vanilla"])
    assert row["barrier_share"] * totals["abs_vanilla"] >= abs(totals["barrier"])  # signed terms cancel in a return
    assert row["action_change"] == pytest.approx(1.0)  # alternating 0, 1
    assert math.isnan(row["mean_velocity"]) and math.isnan(row["actuation_coefficient"])
    assert 0.0 <= row["violation_fraction"] <= 1.0
