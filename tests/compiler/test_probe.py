"""The probe's process cache: a batched probe is kept under the step count it records."""

from bfc.compiler.probe import record_trajectory
from bfc.spec.models import EnvSpec


def test_a_batched_probe_is_reused_when_asked_for_its_own_rounded_step_count():
    env = EnvSpec(id="bfc/PointMass", num_envs=4)
    rounded_up = record_trajectory(env, 10, 0, "random")  # 4 envs: 3 steps each
    assert rounded_up.steps == 12
    # calibration records trajectory.steps, and the compile summary asks for that count again
    assert record_trajectory(env, rounded_up.steps, 0, "random") is rounded_up
    assert record_trajectory(env, 10, 0, "random") is rounded_up
    assert record_trajectory(env, 13, 0, "random").steps == 16
