"""PPO smoke training of the bundled Go1 velocity spec: a few rsl-rl iterations on 8 envs."""

import pytest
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


def test_evaluate_adds_the_tracking_protocol_for_the_velocity_env(tmp_path, monkeypatch):
    from bfc.envs.go1.env import Go1VelocityEnv
    from bfc.evaluate.evaluate import evaluate_run

    short = {"commands": ((0.5, 0.0, 0.0), (1.0, 0.0, 0.0)), "settle_s": 0.1, "duration_s": 0.3}
    monkeypatch.setattr(Go1VelocityEnv, "bfc_tracking_protocol", short)
    spec = tiny_velocity_spec(tmp_path, num_envs=4, steps_per_env=8, iterations=1)
    run = train(spec, out=tmp_path / "run", seed=0)
    summary = evaluate_run(run.root, episodes=1)
    tracking = summary["tracking"]
    assert tracking["settle_s"] == 0.1 and [r["command"] for r in tracking["rows"]] == [[0.5, 0, 0], [1.0, 0, 0]]
    for row in tracking["rows"]:
        assert row["inside_training_range"] and (row["fell"] or row["steps"] == 15)
        assert row["energy_abs_per_step"] >= 0.0 and not row["tracks"]  # one tiny iteration does not walk


@pytest.mark.parametrize(
    ("env_class", "quantity", "width"), [("Go1AngleEnv", "attitude", 2), ("Go1JumpEnv", "height", 1)]
)
def test_evaluate_measures_the_standing_tasks_tracking_in_their_own_quantity(
    tmp_path, monkeypatch, env_class, quantity, width
):
    import bfc.envs.go1.env as go1
    from bfc.evaluate.evaluate import evaluate_run

    cls = getattr(go1, env_class)
    monkeypatch.setattr(cls, "bfc_tracking_protocol", cls.bfc_tracking_protocol | {"settle_s": 0.1, "duration_s": 0.3})
    spec = tiny_velocity_spec(tmp_path, num_envs=4, steps_per_env=8, iterations=1, env_id=cls.env_id)
    run = train(spec, out=tmp_path / "run", seed=0)
    tracking = evaluate_run(run.root, episodes=1)["tracking"]
    assert tracking["quantity"] == quantity and tracking["tolerance"] == cls.bfc_tracking_protocol["tolerance"]
    for row in tracking["rows"]:
        assert row["inside_training_range"] and len(row["tracked"]) == width and row["matched_error"] >= 0.0
        assert "tracking_error_vx" not in row and row["energy_abs_per_step"] >= 0.0


PRIVILEGED_CRITIC = {"obs_groups": {"actor": ["policy"], "critic": ["policy", "privileged"]}}


def test_privileged_critic_trains_exports_and_evaluates(tmp_path):
    from bfc.deploy.export import export_run
    from bfc.envs.go1.env import PRIVILEGED_OBS_NAMES
    from bfc.evaluate.evaluate import evaluate_run

    spec = tiny_velocity_spec(tmp_path, num_envs=4, steps_per_env=8, iterations=1, hyperparameters=PRIVILEGED_CRITIC)
    run = train(spec, out=tmp_path / "run", seed=0)
    state = torch.load(run.root / "final" / "model.pt", weights_only=True)
    first = next(k for k in state["critic_state_dict"] if k.endswith(".weight"))
    assert state["critic_state_dict"][first].shape[1] == 45 + len(PRIVILEGED_OBS_NAMES)
    actor_first = next(k for k in state["actor_state_dict"] if k.endswith(".weight"))
    assert state["actor_state_dict"][actor_first].shape[1] == 45  # the actor reads what a robot can build
    export_run(run.root, tmp_path / "bundle", formats=("torchscript",))
    assert (tmp_path / "bundle" / "manifest.json").is_file()
    assert evaluate_run(run.root, episodes=1)["episodes"] == 1


@pytest.mark.parametrize(
    ("obs_groups", "field"),
    [({"actor": ["policy"], "critic": ["policy", "privilege"]}, "obs_groups.critic"),
     ({"actor": ["policy", "privileged"], "critic": ["policy"]}, "obs_groups.actor")],
)  # fmt: skip
def test_observation_groups_are_checked_against_the_env(tmp_path, obs_groups, field):
    from bfc.errors import BfcSpecError

    spec = tiny_velocity_spec(tmp_path, 4, 8, 1, hyperparameters={"obs_groups": obs_groups})
    with pytest.raises(BfcSpecError, match=field):
        train(spec, out=tmp_path / "run", seed=0)
