"""The loop's observation equals the training env's for the same physical state (layout, scales, order)."""

from __future__ import annotations

import numpy as np
import torch

from bfc.deploy.backends.base import RobotState
from bfc.deploy.manifest import Manifest
from bfc.deploy.observation import ObservationBuilder, projected_gravity, roll_pitch
from bfc.envs.go1.env import Go1VelocityEnv
from bfc.envs.go1.rotations import quat_from_roll_pitch_yaw, quat_rotate_inverse
from bfc.envs.go1.rotations import roll_pitch as env_roll_pitch


def test_observation_matches_training_env(manifest: Manifest) -> None:
    env = Go1VelocityEnv(num_envs=3, eval_mode=True)
    env.reset(seed=3)
    gen = torch.Generator().manual_seed(0)
    build = ObservationBuilder(manifest)
    for _ in range(12):  # random actions: the trunk tilts and spins, joints move
        env.step(2.0 * torch.randn(3, 12, generator=gen))
    expected = env._observe().numpy()
    qpos, qvel = env.physics.qpos.numpy(), env.physics.qvel.numpy()
    for i in range(3):
        state = RobotState(
            q=qpos[i, 7:], qd=qvel[i, 6:], tau_est=np.zeros(12), quat=qpos[i, 3:7], gyro=qvel[i, 3:6], timestamp=0.0
        )
        obs = build(state, env.commands[i].numpy(), env.actions[i].numpy())
        assert obs.dtype == np.float32 and obs.shape == (45,)
        np.testing.assert_allclose(obs, expected[i], atol=1e-5)
    assert np.abs(expected[:, 3:5]).max() > 1e-3  # not level: gravity was really rotated
    env.close()


def test_gravity_and_tilt_helpers_match_the_env() -> None:
    gen = torch.Generator().manual_seed(0)
    r, p, y = (torch.rand(64, generator=gen) * 2 - 1) * 1.4, (torch.rand(64, generator=gen) * 2 - 1) * 1.4, None
    y = torch.rand(64, generator=gen) * 6.0
    quat = quat_from_roll_pitch_yaw(r, p, y)
    g_env = quat_rotate_inverse(quat, torch.tensor([[0.0, 0.0, -1.0]]).expand(64, 3)).numpy()
    roll_env, pitch_env = env_roll_pitch(quat)
    for i in range(64):
        np.testing.assert_allclose(projected_gravity(quat[i].numpy()), g_env[i], atol=1e-6)
        np.testing.assert_allclose(roll_pitch(quat[i].numpy()), (roll_env[i], pitch_env[i]), atol=1e-5)
        np.testing.assert_allclose(roll_pitch(quat[i].numpy()), (r[i], p[i]), atol=1e-5)
