"""``weight: auto``: a seeded probe sets the weight so the barrier is ``target`` times the task reward."""

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml
from array_api_compat import array_namespace
from typer.testing import CliRunner

from bfc.barrier import kernel_names, register_kernel
from bfc.cli import app
from bfc.compiler import compile_spec, read_lock, write_lock
from bfc.compiler.probe import record_trajectory
from bfc.errors import BfcSpecError

from ..conftest import REPO, SPECS

ZERO_REWARD_ENV = "BfcTestZeroReward-v0"
ZERO_KERNEL = "test_calibrate_zero"


class ZeroRewardEnv(gym.Env):
    """A random walk on a flat Box whose reward is always 0 (20-step episodes)."""

    metadata = {"render_modes": []}
    dt = 0.05

    def __init__(self):
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(3,), dtype=np.float64)
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float64)
        self.state = np.zeros(3)
        self.t = 0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.state = np.zeros(3)
        self.t = 0
        return self.state.copy(), {}

    def step(self, action):
        self.state = self.state + 0.2 * np.asarray(action, dtype=np.float64)
        self.t += 1
        return self.state.copy(), 0.0, False, self.t >= 20, {}


if ZERO_REWARD_ENV not in gym.registry:
    gym.register(id=ZERO_REWARD_ENV, entry_point=ZeroRewardEnv)


def zero_kernel(s, lower, upper):
    xp = array_namespace(s)
    return xp.zeros(s.shape[0], dtype=s.dtype), xp.zeros_like(s)


if ZERO_KERNEL not in kernel_names():
    register_kernel(ZERO_KERNEL)(zero_kernel)


def cartpole(**barrier) -> dict:
    base = {
        "name": "pole",
        "type": "quadratic",
        "indices": [0, 2],
        "bounds": [[-2.4, 2.4], [-0.2095, 0.2095]],
        "delta": {"a": 1.0},
        "hdot": "difference",
        "gamma": 0.5,
        "weight": "auto",
        "calibration": {"target": 0.1, "steps": 300, "seed": 3},
    }
    return {"env": "CartPole-v1", "barriers": [{k: v for k, v in (base | barrier).items() if v is not None}]}


def cheetah(**barrier) -> dict:
    base = {
        "name": "joints",
        "type": "exponential",
        "joints": ["b*", "f*"],
        "bounds": {"from": "robot"},
        "delta": {"a": 0.1, "b": 10.0},
        "weight": "auto",
        "calibration": {"target": 0.25, "steps": 300, "seed": 1},
    }
    return {"env": "HalfCheetah-v5", "robot": "env", "scale_by_dt": True, "barriers": [base | barrier]}


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data):
        return True


def write_spec(tmp_path, data, name="spec.yaml"):
    path = tmp_path / name
    # No anchors: a spec may not contain YAML aliases, and safe_dump writes one for a list used twice.
    path.write_text(yaml.dump(data, Dumper=_NoAliases, sort_keys=False))
    return path


def spec_error(path) -> BfcSpecError:
    with pytest.raises(BfcSpecError) as info:
        compile_spec(path)
    return info.value


@pytest.mark.parametrize("make", [cartpole, cheetah], ids=["cartpole", "halfcheetah"])
def test_auto_weight_is_reproducible_recorded_and_hits_the_target(tmp_path, make):
    data = make()
    settings = data["barriers"][0]["calibration"]
    path = write_spec(tmp_path, data)
    first, second = compile_spec(path), compile_spec(path)
    (barrier,) = first.resolved.barriers
    assert barrier.weight == second.resolved.barriers[0].weight
    assert barrier.weight > 0 and barrier.weight != 1.0
    assert first.resolved.content_hash() == second.resolved.content_hash()
    assert first.barrier.terms[0].weight == barrier.weight

    record = barrier.calibration
    assert record is not None
    assert (record.target, record.steps, record.seed, record.actions) == (
        settings["target"],
        settings["steps"],
        settings["seed"],
        "random",
    )
    assert record.weight == barrier.weight
    assert record.episodes >= 1 and record.task_mean_abs > 0 and record.barrier_mean_abs > 0
    assert record.weight == pytest.approx(record.target * record.task_mean_abs / record.barrier_mean_abs, rel=1e-12)

    # The lock carries the record, and reads back with it.
    lock = write_lock(first.resolved, tmp_path / "spec.lock.json")
    written = json.loads(lock.read_text())["resolved"]["barriers"][0]
    assert written["calibration"]["weight"] == barrier.weight
    assert set(written["calibration"]) == {
        "target",
        "steps",
        "seed",
        "actions",
        "episodes",
        "task_mean_abs",
        "barrier_mean_abs",
        "weight",
    }
    assert read_lock(lock).barriers[0].calibration == record

    # Re-measure the probe with the calibrated barrier: its magnitude is target times the task reward's.
    trajectory = record_trajectory(first.resolved.env, settings["steps"], settings["seed"], "random")
    assert trajectory.steps == record.steps and trajectory.episodes == record.episodes
    task = float(np.mean(np.abs(trajectory.reward)))
    assert task == pytest.approx(record.task_mean_abs, rel=1e-12)
    shaped = float(np.mean(np.abs(first.barrier(trajectory.obs, trajectory.prev).reward)))
    assert shaped / task == pytest.approx(settings["target"], rel=0.1)


def _with_barrier(resolved, index, **changes):
    barriers = list(resolved.barriers)
    barriers[index] = barriers[index].model_copy(update=changes)
    return resolved.model_copy(update={"barriers": barriers})


def test_a_rerun_probe_that_differs_in_the_last_digits_still_trains_like_the_lock(tmp_path):
    """Another CPU sums the probe's floats in another order; a resume must not call that a different spec."""
    data = cartpole()
    fixed = {k: v for k, v in data["barriers"][0].items() if k not in ("calibration", "weight")}
    data["barriers"].append(fixed | {"name": "fixed", "weight": 0.3})
    recorded = compile_spec(write_spec(tmp_path, data)).resolved
    auto = recorded.barriers[0]
    noise = 1 + 6.6e-10  # the difference measured between two machines on the Go1 velocity spec
    rerun = _with_barrier(
        recorded,
        0,
        weight=auto.weight * noise,
        calibration=auto.calibration.model_copy(update={"weight": auto.weight * noise}),
    )
    assert rerun.content_hash() != recorded.content_hash()
    assert recorded.trains_like(rerun) and rerun.trains_like(recorded)
    # A real change of the calibrated weight, or any change of a weight set by hand, is another training.
    assert not recorded.trains_like(_with_barrier(recorded, 0, weight=auto.weight * 1.001))
    assert not recorded.trains_like(_with_barrier(recorded, 1, weight=0.3 * noise))


def test_calibration_defaults_and_a_second_term_keep_their_weight(tmp_path):
    data = cartpole(calibration=None)
    fixed = {k: v for k, v in data["barriers"][0].items() if k != "calibration"} | {"name": "fixed", "weight": 0.3}
    data["barriers"].append(fixed)
    auto, kept = compile_spec(write_spec(tmp_path, data)).resolved.barriers
    record = auto.calibration
    assert (record.target, record.steps, record.seed) == (0.1, 2000, 0)
    assert record.episodes > 10  # CartPole under random actions falls within tens of steps
    assert record.task_mean_abs == 1.0  # CartPole pays 1 per step
    assert kept.weight == 0.3 and kept.calibration is None


def test_auto_weight_calibrates_with_shaping_off(tmp_path):
    shaped = compile_spec(write_spec(tmp_path, cartpole(), "shaped.yaml")).resolved.barriers[0]
    vanilla_data = cartpole() | {"shaping": False}
    vanilla = compile_spec(write_spec(tmp_path, vanilla_data, "vanilla.yaml"))
    (barrier,) = vanilla.resolved.barriers
    assert vanilla.loaded.spec.shaping is False
    assert barrier.calibration is not None and barrier.weight != 1.0
    assert barrier.weight == shaped.weight  # the same probe: shaping changes the reward, not the dynamics


def test_calibration_needs_weight_auto(tmp_path):
    error = spec_error(write_spec(tmp_path, cartpole(weight=2.0)))
    assert error.field == "barriers.0.calibration"
    assert "weight: auto" in error.message


@pytest.mark.parametrize(
    ("calibration", "field", "message"),
    [
        ({"target": 0}, "barriers.0.calibration.target", "greater than 0"),
        ({"target": -0.5}, "barriers.0.calibration.target", "greater than 0"),
        ({"steps": 5}, "barriers.0.calibration.steps", "greater than or equal to 10"),
        ({"seed": -1}, "barriers.0.calibration.seed", "greater than or equal to 0"),
    ],
)
def test_bad_calibration_settings_name_their_field(tmp_path, calibration, field, message):
    error = spec_error(write_spec(tmp_path, cartpole(calibration=calibration)))
    assert error.field == field, str(error)
    assert message in error.message


@pytest.mark.parametrize("weight", [-1, -0.5, "autox", "AUTO", True])
def test_bad_weight_is_one_error_at_weight(tmp_path, weight):
    error = spec_error(write_spec(tmp_path, cartpole(weight=weight, calibration=None)))
    assert error.field == "barriers.0.weight", str(error)
    assert "problems" not in str(error), "one message, not one per branch of the number | 'auto' union"
    assert "'auto'" in str(error) or "weight: auto" in str(error)


def test_a_task_reward_that_is_always_zero_cannot_be_matched(tmp_path):
    data = {
        "env": ZERO_REWARD_ENV,
        "barriers": [
            {
                "name": "walk",
                "type": "quadratic",
                "indices": [0, 1, 2],
                "bounds": [[-1.0, 1.0]],
                "delta": {"a": 1.0},
                "hdot": "difference",
                "weight": "auto",
                "calibration": {"steps": 50},
            }
        ],
    }
    error = spec_error(write_spec(tmp_path, data))
    assert error.field == "barriers.0.weight", str(error)
    assert "task reward" in error.message and "50" in error.message
    assert error.fix


def test_a_barrier_that_is_always_zero_cannot_be_scaled(tmp_path):
    zero = {
        "name": "zero",
        "type": "custom",
        "kernel": ZERO_KERNEL,
        "indices": [2],
        "bounds": [[-1.0, 1.0]],
        "hdot": "none",
        "weight": "auto",
        "calibration": {"steps": 50},
    }
    error = spec_error(write_spec(tmp_path, {"env": "CartPole-v1", "barriers": [zero]}))
    assert error.field == "barriers.0.weight", str(error)
    assert "'zero'" in error.message and "is 0 on every" in error.message


def test_specs_without_auto_weight_keep_their_lock_hash(tmp_path):
    resolved = compile_spec(SPECS / "cartpole/quadratic.yaml").resolved
    dumped = resolved.model_dump(mode="json")
    assert all("calibration" not in barrier for barrier in dumped["barriers"])
    assert all("calibration" not in barrier for barrier in resolved.lock()["resolved"]["barriers"])
    lock = write_lock(resolved, tmp_path / "quadratic.lock.json")
    assert "calibration" not in lock.read_text()
    assert read_lock(lock).content_hash() == resolved.content_hash()
    # A lock written by an earlier bfc (committed with the CartPole results) still matches its hash.
    old = REPO / "results/cartpole/quadratic/seed_0/lock.json"
    if not old.exists():
        pytest.skip("the committed CartPole results are not in this checkout")
    assert "calibration" not in old.read_text()
    assert read_lock(old).barriers[0].calibration is None


def test_bfc_compile_prints_the_calibrated_weight(tmp_path):
    path = write_spec(tmp_path, cartpole())
    result = CliRunner().invoke(app, ["compile", str(path), "--no-lock"])
    assert result.exit_code == 0, result.output
    weight = compile_spec(path).resolved.barriers[0].weight
    line = next(line for line in result.output.splitlines() if line.startswith("weight: auto [pole] ="))
    assert f"{weight:.6g}" in line
    assert "300 random-action steps" in line and "seed 3" in line


def test_bfc_compile_of_a_bad_calibration_is_a_user_error(tmp_path):
    path = write_spec(tmp_path, cartpole(weight=0.5))
    result = CliRunner().invoke(app, ["compile", str(path), "--no-lock"])
    assert result.exit_code == 2, result.output
    assert "Traceback" not in result.output
    assert result.stderr.startswith("error: ") and "field 'barriers.0.calibration'" in result.stderr


def test_a_calibrated_weight_above_the_cap_is_refused(tmp_path, monkeypatch):
    import bfc.compiler.calibrate as calibrate

    monkeypatch.setattr(calibrate, "term_magnitude", lambda *args: 1e-12)  # a barrier that is nearly 0 everywhere
    error = spec_error(write_spec(tmp_path, cartpole(weight="auto")))
    assert error.field == "barriers.0.weight" and "above the cap" in error.message


def test_probe_bounds_counts_the_steps_outside_each_entry_and_the_models_limits_apart(tmp_path):
    from bfc.compiler.calibrate import probe_bounds
    from bfc.compiler.probe import Trajectory

    barrier = compile_spec(write_spec(tmp_path, cartpole())).resolved.barriers[0]  # bounds written in the spec
    # x in [-2.4, 2.4] (obs 0), theta in [-0.2095, 0.2095] (obs 2): outside on steps 1 (x), 2 (theta), 3 (both).
    obs = np.array([[0.0, 0, 0.0, 0], [3.0, 0, 0.0, 0], [0.0, 0, -0.3, 0], [-2.5, 0, 0.25, 0]])
    trajectory = Trajectory(obs, obs, np.ones(4), np.ones(4, bool), np.ones(4, bool), 0.02, 4)
    probe = probe_bounds(barrier, trajectory, dt=0.02)
    assert probe.steps == 4 and probe.outside == 0.75
    assert probe.by_entry == {"obs[0]": 0.5, "obs[2]": 0.5}
    assert probe.model_limits_outside == 0.0 and not probe.model_limits_soft


def test_bfc_compile_warns_when_random_actions_live_past_a_models_soft_joint_limits(tmp_path):
    # The Ant's MuJoCo limits are soft: its gear-150 motors push the joints through them on most random steps.
    data = yaml.safe_load((SPECS / "walkers/ppo-10m/ant-exp.yaml").read_text())
    data["barriers"][0]["calibration"] = {"steps": 320, "seed": 0}
    data.pop("trainer")
    path = write_spec(tmp_path, data)
    result = CliRunner().invoke(app, ["compile", str(path), "--no-lock"])
    assert result.exit_code == 0, result.output
    text = " ".join(result.output.split())
    assert "bounds under the probe [joint_angles]: outside on" in text and "320 random-action steps" in text
    assert "ankle_1" in text.split("bounds under the probe")[1]
    assert "WARNING [joint_angles]: random actions are past the robot model's limits on" in text
    assert "bounds.margin < 0 widens" in text
    # The lock does not carry the probe's count: a compile with it hashes as one without.
    assert compile_spec(path).resolved.content_hash()[:16] in text

    # Bounds narrowed inside the model's limits are the spec's wish, not limits the simulator fails to hold.
    data["barriers"][0]["bounds"] = {"from": "robot", "soft_factor": 0.9}
    narrowed = CliRunner().invoke(app, ["compile", str(write_spec(tmp_path, data, "narrowed.yaml")), "--no-lock"])
    assert narrowed.exit_code == 0, narrowed.output
    assert "bounds under the probe [joint_angles]" in narrowed.output
    assert "past the robot model's limits" not in " ".join(narrowed.output.split())


def test_bfc_compile_does_not_call_bounds_written_in_the_spec_soft(tmp_path):
    # CartPole's random actions let the pole fall past the spec's 12 degrees: outside, but not a model's limits.
    path = write_spec(tmp_path, cartpole())
    result = CliRunner().invoke(app, ["compile", str(path), "--no-lock"])
    assert result.exit_code == 0, result.output
    line = next(line for line in result.output.splitlines() if line.startswith("bounds under the probe [pole]"))
    assert "300 random-action steps" in line
    assert "past the robot model's limits" not in result.output
