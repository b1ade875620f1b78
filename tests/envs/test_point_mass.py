import warnings

import gymnasium as gym
import torch
from gymnasium.utils.env_checker import check_env

import bfc.envs  # noqa: F401 - registers bfc/ envs
from bfc.envs.batched import BatchedEnv
from bfc.envs.point_mass import PointMassEnv


def test_gymnasium_view_passes_check_env():
    env = gym.make("bfc/PointMass")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env.unwrapped, skip_render_check=True)


def test_batched_env_shapes_autoreset_and_seeding():
    env = PointMassEnv(num_envs=8, max_episode_length=5)
    assert isinstance(env, BatchedEnv)
    first = env.reset(seed=3)
    again = PointMassEnv(num_envs=8, max_episode_length=5).reset(seed=3)
    assert torch.equal(first, again)
    for _t in range(5):
        out = env.step(torch.ones(8, 2))
        assert out.obs.shape == (8, 6) and out.reward.shape == (8,)
    assert out.truncated.all() and not out.terminated.any()
    assert not torch.equal(out.obs, out.final_obs)  # auto-reset happened; final_obs is the state reached
    assert (env.episode_length_buf == 0).all()


def test_leaving_the_arena_terminates():
    env = PointMassEnv(num_envs=2, max_episode_length=10_000)
    env.reset(seed=0)
    terminated = torch.zeros(2, dtype=torch.bool)
    for _ in range(400):
        out = env.step(torch.tensor([[1.0, 0.0], [0.0, 0.0]]))
        terminated |= out.terminated
    assert terminated[0] and not terminated[1]
