"""PPO smoke training of the bundled Go1 velocity spec: a few rsl-rl iterations on 8 envs."""

from pathlib import Path

import torch
import yaml

from bfc.train.run import train

SPEC = Path(__file__).resolve().parents[3] / "specs" / "go1" / "velocity-exp.yaml"


def test_ppo_smoke_on_the_bundled_go1_spec(tmp_path):
    raw = yaml.safe_load(SPEC.read_text())
    raw["robot"] = [str((SPEC.parent / p).resolve()) for p in raw["robot"]]
    raw["trainer"] = {
        "algo": "rsl_rl.ppo",
        "num_envs": 8,
        "timesteps": 3 * 8 * 16,
        "checkpoint_every": 8 * 16,
        "hyperparameters": {"num_steps_per_env": 16, "actor": {"hidden_dims": [32]}, "critic": {"hidden_dims": [32]}},
    }
    spec = tmp_path / "velocity-exp.yaml"
    spec.write_text(yaml.safe_dump(raw))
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
