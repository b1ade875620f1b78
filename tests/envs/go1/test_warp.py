"""The mujoco-warp physics backend against the MuJoCo CPU backend (warp runs its kernels on the CPU here).

Tolerances: MJWarp computes in float32, the CPU backend in float64. Over the 40 control steps (0.8 s, feet
landing, domain randomisation and pushes on) checked here, the two stay within about 1e-5 of each other; the
test allows 1e-3 on observations and joint positions, 1e-4 on each reward term and 1e-3 J on energy, and
requires identical terminations.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

pytest.importorskip("mujoco_warp")

from bfc.envs.go1 import Go1VelocityEnv
from bfc.envs.go1.physics import PhysicsBackend
from bfc.envs.go1.randomization import DomainRandConfig
from bfc.errors import BfcSpecError

from .conftest import VELOCITY_SPEC, tiny_velocity_spec

N = 4


def _pair(**kwargs: object) -> tuple[Go1VelocityEnv, Go1VelocityEnv]:
    dr = DomainRandConfig(push_interval_s=0.3)  # pushes inside the horizon, through set_qvel
    options = {"num_envs": N, "domain_rand": True, "obs_noise": False, "dr_config": dr} | kwargs
    return Go1VelocityEnv(**options), Go1VelocityEnv(**options, backend="warp")


@pytest.fixture(scope="module")
def pair():
    cpu, warp = _pair()
    yield cpu, warp
    cpu.close()
    warp.close()


def test_warp_backend_is_a_physics_backend(pair):
    _, warp = pair
    assert isinstance(warp.physics, PhysicsBackend)
    assert warp.physics.qpos.dtype == torch.float32
    assert warp.physics.qpos.shape == (N, 19) and warp.physics.qvel.shape == (N, 18)


def test_same_randomised_parameters_on_both_backends(pair):
    cpu, warp = pair
    cpu.reset(seed=5)
    warp.reset(seed=5)
    for env in range(N):
        a, b = cpu.physics.model_params(env), warp.physics.model_params(env)
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_allclose(a[key], b[key], rtol=1e-6, atol=1e-6, err_msg=key)
    # randomisation really differs between envs, so the check above is not comparing constants
    assert np.ptp([cpu.physics.model_params(e)["friction"][0] for e in range(N)]) > 0.0


def test_same_trajectories_rewards_and_terminations(pair):
    cpu, warp = pair
    obs_cpu, obs_warp = cpu.reset(seed=3), warp.reset(seed=3)
    torch.testing.assert_close(obs_cpu, obs_warp)
    generator = torch.Generator().manual_seed(1)
    feet_contacts = 0
    for _ in range(40):
        actions = 0.5 * torch.randn(N, 12, generator=generator)
        a, b = cpu.step(actions), warp.step(actions)
        torch.testing.assert_close(a.obs, b.obs, atol=1e-3, rtol=0)
        torch.testing.assert_close(cpu.physics.qpos.float(), warp.physics.qpos, atol=1e-3, rtol=0)
        torch.testing.assert_close(a.reward, b.reward, atol=1e-4, rtol=0)
        assert a.log.keys() == b.log.keys()
        for key in a.log:
            atol = 1e-3 if key.startswith("energy") else 1e-4
            torch.testing.assert_close(a.log[key], b.log[key], atol=atol, rtol=0, msg=key)
        assert torch.equal(a.terminated, b.terminated) and torch.equal(a.truncated, b.truncated)
        feet_contacts += int(cpu.last_feet_contact.sum())
        assert torch.equal(cpu.last_feet_contact, warp.last_feet_contact)
    assert feet_contacts > 0  # the feet landed: contact physics was compared, not free fall


def test_same_after_a_partial_reset(pair):
    cpu, warp = pair
    cpu.reset(seed=7)
    warp.reset(seed=7)
    actions = torch.full((N, 12), 0.3)
    for _ in range(5):
        cpu.step(actions)
        warp.step(actions)
    ids = torch.tensor([1, 3])
    cpu._reset_envs(ids)
    warp._reset_envs(ids)
    for _ in range(5):
        a, b = cpu.step(actions), warp.step(actions)
    torch.testing.assert_close(a.obs, b.obs, atol=1e-3, rtol=0)
    torch.testing.assert_close(cpu.episode_length_buf, warp.episode_length_buf)


def test_step_makes_no_host_copies(pair, monkeypatch):
    """Observations, rewards and the barrier stay torch tensors on the env's device: no .cpu() / .numpy()."""
    from bfc.inject.factory import make_rsl_rl_env

    _, warp = pair
    env = make_rsl_rl_env(VELOCITY_SPEC, num_envs=N, device="cpu")
    env.env.close()
    env.env = warp  # the adapter around the warp env built above (building one compiles nothing new)
    env.get_observations()

    def refuse(self: torch.Tensor, *args: object, **kwargs: object) -> None:
        raise AssertionError("host copy in the step path")

    monkeypatch.setattr(torch.Tensor, "cpu", refuse)
    monkeypatch.setattr(torch.Tensor, "numpy", refuse)
    for _ in range(3):
        obs, rewards, dones, extras = env.step(torch.zeros(N, 12))
    assert rewards.shape == (N,) and obs["policy"].shape == (N, 45)


def test_unknown_backend_and_numpy_pd_on_warp_are_errors():
    with pytest.raises(BfcSpecError, match="unknown physics backend"):
        Go1VelocityEnv(num_envs=1, backend="bullet")
    with pytest.raises(BfcSpecError, match="pd_in_physics"):
        Go1VelocityEnv(num_envs=1, backend="warp", pd_in_physics=False)


def test_env_spec_backend_reaches_the_env(tmp_path):
    import yaml

    from bfc.compiler.compile import compile_spec
    from bfc.inject.factory import make_rsl_rl_env
    from bfc.spec.load import load_spec

    raw = yaml.safe_load(VELOCITY_SPEC.read_text(encoding="utf-8"))
    raw["robot"] = [str((VELOCITY_SPEC.parent / p).resolve()) for p in raw["robot"]]
    raw["env"]["backend"] = "warp"
    spec = tmp_path / "warp.yaml"
    spec.write_text(yaml.safe_dump(raw), encoding="utf-8")
    compiled = compile_spec(load_spec(spec))
    assert compiled.resolved.env.backend == "warp"
    env = make_rsl_rl_env(compiled, num_envs=2)
    try:
        assert type(env.env.physics).__name__ == "WarpBackend"
    finally:
        env.env.close()
    # the lock records the backend, so a run cannot be resumed on the other one unnoticed
    assert compiled.resolved.lock()["resolved"]["env"]["backend"] == "warp"


def test_bfc_train_backend_warp_end_to_end(tmp_path):
    """``bfc train --backend warp``: rsl-rl PPO on the warp env; the run's spec copy and lock say warp."""
    import yaml
    from typer.testing import CliRunner

    from bfc.cli import app
    from bfc.compiler.lock import read_lock

    # 50-step evaluation episodes
    spec = tiny_velocity_spec(
        tmp_path, num_envs=4, steps_per_env=8, iterations=2, hidden=16, env_kwargs={"episode_length_s": 1.0}
    )
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["train", str(spec), "--backend", "warp", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "finished, 64 steps" in result.output
    assert read_lock(out / "lock.json").env.backend == "warp"
    assert yaml.safe_load((out / "spec.yaml").read_text(encoding="utf-8"))["env"]["backend"] == "warp"
    # evaluated on its own backend and on MuJoCo's CPU one (sim-to-sim): the same episode to float32 precision
    summaries = {}
    for backend in ("warp", "mujoco"):
        result = CliRunner().invoke(app, ["evaluate", str(out), "--episodes", "2", "--backend", backend])
        assert result.exit_code == 0, result.output
        summaries[backend] = json.loads((out / "eval" / "summary.json").read_text(encoding="utf-8"))
        assert summaries[backend]["physics_backend"] == backend
    for key in ("return_vanilla", "return_shaped", "energy_abs", "length"):
        assert summaries["warp"]["mean"][key] == pytest.approx(summaries["mujoco"]["mean"][key], rel=1e-3), key
    # the CPU device is what this machine has; asking for CUDA without one is a user error before anything starts
    if not torch.cuda.is_available():
        result = CliRunner().invoke(app, ["train", str(spec), "--device", "cuda", "--out", str(tmp_path / "gpu")])
        assert result.exit_code == 2 and "trainer.device" in result.output
        assert not (tmp_path / "gpu").exists()
