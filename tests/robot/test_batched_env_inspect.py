"""``bfc inspect bounds bfc/Ant-v5`` shows what ``Ant-v5`` shows: the batched walker is Gymnasium's model."""

import dataclasses

from bfc.robot.gym_env import load_gym_env_model


def _joints(env_id):
    description = load_gym_env_model(env_id)
    return [dataclasses.asdict(j) for j in description.joints]


def test_batched_ant_resolves_like_gymnasiums_ant():
    assert _joints("bfc/Ant-v5") == _joints("Ant-v5")
