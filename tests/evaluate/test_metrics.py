import math

import gymnasium as gym
import numpy as np
import pytest

import bfc
from bfc.evaluate.energy import CartPoleEnergy, MujocoEnergy, energy_meter_for
from bfc.evaluate.episode import EpisodeMetrics
from bfc.evaluate.metrics import action_smoothness, actuation_coefficient, bound_violations, timesteps_to_reach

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


def test_cartpole_energy_is_force_times_displacement():
    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    meter = energy_meter_for(env)
    assert isinstance(meter, CartPoleEnergy)
    x0 = env.unwrapped.state[0]
    meter.before()
    env.step(0)
    work, work_abs = meter.after(0)
    assert work == pytest.approx(-10.0 * (env.unwrapped.state[0] - x0))
    assert work_abs == pytest.approx(abs(work))


def test_episode_metrics_sum_the_info_terms_and_report_at_the_end():
    shaped = bfc.make_env(SPECS / "cartpole/quadratic.yaml")
    env = EpisodeMetrics(shaped, shaped.barrier)
    env.reset(seed=1)
    totals = {"shaped": 0.0, "vanilla": 0.0, "barrier": 0.0}
    steps = 0
    while True:
        _, reward, terminated, truncated, info = env.step(steps % 2)
        steps += 1
        totals["shaped"] += reward
        totals["vanilla"] += info["reward_vanilla"]
        totals["barrier"] += info["reward_barrier"]
        if terminated or truncated:
            break
    row = info["bfc_episode"]
    assert row["length"] == steps
    assert row["return_shaped"] == pytest.approx(totals["shaped"])
    assert row["return_vanilla"] == pytest.approx(totals["vanilla"])
    assert row["return_barrier/pole_angle"] == pytest.approx(totals["barrier"])
    assert row["action_change"] == pytest.approx(1.0)  # alternating 0, 1
    assert math.isnan(row["mean_velocity"]) and math.isnan(row["actuation_coefficient"])
    assert 0.0 <= row["violation_fraction"] <= 1.0
