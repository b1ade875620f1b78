"""PPO smoke training of the bundled Go1 velocity spec: a few rsl-rl iterations on 8 envs."""

import torch

from bfc.train.run import train

from .conftest import tiny_velocity_spec


def test_ppo_smoke_on_the_bundled_go1_spec(tmp_path):
    spec = tiny_velocity_spec(tmp_path, num_envs=8, steps_per_env=16, iterations=3)
    run = train(spec, out=tmp_path / "run", seed=0)
    info = run.read_info()
    assert info["status"] == "finished" and info["timesteps_done"] == 384 and info["shaping"] is True
    state = torch.load(run.root / "final" / "model.pt", weights_only=True)
    assert state["iterations_done"] == 3 and "actor_state_dict" in state
    rows = run.read_episodes()
    assert rows, "8 envs x 48 steps: rsl-rl's random initial episode lengths end some episodes"
    row = rows[0]
    for key in ("return_vanilla", "return_barrier/joint_angles", "energy", "energy_abs", "action_change",
                "violation_fraction"):  # fmt: skip
        assert key in row and row[key] is not None
    assert any(run.tensorboard.rglob("events.out.tfevents*"))
