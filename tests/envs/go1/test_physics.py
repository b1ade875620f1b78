import mujoco
import numpy as np
import pytest
import torch

from bfc.envs.go1.model import CONTACT_GEOMS, DEFAULT_POSE, JOINT_NAMES, TORQUE_LIMITS, build_model
from bfc.envs.go1.physics import MujocoCpuBackend, PhysicsBackend, PhysicsParams
from bfc.envs.go1.randomization import nominal_params


def _standing_state(n: int, height: float = 0.35) -> tuple[torch.Tensor, torch.Tensor]:
    qpos = torch.zeros(n, 19, dtype=torch.float64)
    qpos[:, 2] = height
    qpos[:, 3] = 1.0
    qpos[:, 7:] = torch.from_numpy(DEFAULT_POSE)
    return qpos, torch.zeros(n, 18, dtype=torch.float64)


def test_model_keeps_joint_order_and_drops_textures():
    model = build_model()
    assert model.ntex == 0 and model.nmat == 0
    assert tuple(model.joint(int(model.actuator_trnid[a, 0])).name for a in range(model.nu)) == JOINT_NAMES
    np.testing.assert_allclose(model.actuator_forcerange[:, 1], TORQUE_LIMITS)
    assert all(model.sensor(f"{g}_floor_contact").dim[0] == 1 for g in CONTACT_GEOMS)


def test_actuator_pd_matches_numpy_pd_and_the_pd_law():
    backends = [MujocoCpuBackend(2, pd_in_physics=True), MujocoCpuBackend(2, pd_in_physics=False)]
    assert all(isinstance(b, PhysicsBackend) for b in backends)
    ids = torch.arange(2)
    target = torch.from_numpy(DEFAULT_POSE).repeat(2, 1)
    target[1, 2] += 0.3
    for backend in backends:
        backend.reset(ids, *_standing_state(2))
    outs = []
    for _ in range(20):
        outs = [b.step(target, substeps=4) for b in backends]
    np.testing.assert_allclose(backends[0].qpos.numpy(), backends[1].qpos.numpy(), atol=2e-3)
    np.testing.assert_allclose(outs[0].joint_torque.numpy(), outs[1].joint_torque.numpy(), atol=0.1)
    # the first substep's torque is the PD law on the state before the step
    backend = backends[0]
    q0, qd0 = backend.qpos[:, 7:].clone(), backend.qvel[:, 6:].clone()
    out = backend.step(target, substeps=4)
    expected = np.clip(20.0 * (target - q0).numpy() - 0.5 * qd0.numpy(), -TORQUE_LIMITS, TORQUE_LIMITS)
    np.testing.assert_allclose(out.joint_torque[0].numpy(), expected, atol=1e-9)
    np.testing.assert_allclose(out.joint_pos[0].numpy(), q0.numpy())
    for b in backends:
        b.close()


def test_torques_are_clipped_to_the_actuator_range():
    backend = MujocoCpuBackend(1)
    backend.reset(torch.arange(1), *_standing_state(1))
    target = torch.from_numpy(DEFAULT_POSE + np.tile([2.0, 2.0, 2.0], 4))[None]
    out = backend.step(target, substeps=1)
    np.testing.assert_allclose(out.joint_torque[0, 0].numpy(), TORQUE_LIMITS)
    backend.close()


def test_contacts_feet_on_floor_and_trunk_on_floor():
    backend = MujocoCpuBackend(2)
    qpos, qvel = _standing_state(2)
    qpos[1, 2] = 0.05  # trunk box (half height 0.057) pushed into the floor
    backend.reset(torch.arange(2), qpos, qvel)
    target = torch.from_numpy(DEFAULT_POSE).repeat(2, 1)
    for _ in range(25):
        out = backend.step(target, substeps=4)
        if _ == 0:
            assert out.contacts[0, 1, 0]  # trunk of env 1 touches at once
    standing = out.contacts[-1, 0]
    assert not standing[0] and standing[1:].all()
    backend.close()


def test_set_params_writes_only_the_given_envs_models():
    backend = MujocoCpuBackend(3)
    params = nominal_params(1, 20.0, 0.5, torch.device("cpu"))
    params = PhysicsParams(
        friction=torch.tensor([1.1]),
        added_mass=torch.tensor([1.5]),
        com_offset=torch.tensor([[0.01, -0.02, 0.0]]),
        kp=params.kp * 1.1,
        kd=params.kd * 0.9,
        motor_strength=params.motor_strength * 0.95,
    )
    backend.set_params(torch.tensor([1]), params)
    changed, untouched = backend.model_params(1), backend.model_params(0)
    assert np.allclose(changed["friction"], 1.1) and np.allclose(untouched["friction"], 0.8)
    assert changed["trunk_mass"] == pytest.approx(5.204 + 1.5) and untouched["trunk_mass"] == pytest.approx(5.204)
    np.testing.assert_allclose(changed["trunk_com"], [0.0223 + 0.01, 0.002 - 0.02, -0.0005])
    np.testing.assert_allclose(changed["actuator_gain"], 0.95 * 22.0)
    np.testing.assert_allclose(changed["actuator_bias"], np.tile([0.0, -0.95 * 22.0, -0.95 * 0.45], (12, 1)))
    np.testing.assert_allclose(untouched["actuator_bias"], np.tile([0.0, -20.0, -0.5], (12, 1)))
    assert backend.models[1].geom_friction[0, 0] == pytest.approx(1.1)  # the floor too (MuJoCo takes the max)
    assert int(backend.models[0].opt.cone) == int(mujoco.mjtCone.mjCONE_ELLIPTIC)
    backend.close()
