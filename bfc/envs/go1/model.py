"""The Go1 model as the env simulates it: files, joint order, default pose, and the compiled ``MjModel``.

The robot files live in ``robots/go1/`` (see its README). :func:`build_model` compiles ``scene.xml`` with three
changes made through ``mujoco.MjSpec`` (the files on disk are not touched):

- textures and materials are dropped (:func:`~bfc.envs.mujoco_batched.model.strip_visual_assets`; the skybox
  alone is 4.7 MB per model; without it a model is about 36 kB, so one model per env is cheap: 4096 envs hold
  about 150 MB of models);
- sensors are added: one ``contact`` sensor (``data="found"``) between the floor and each of the trunk and
  the four feet, and one ``actuatorfrc`` sensor per actuator (the joint torque MuJoCo applied);
- with ``pd_in_physics=True`` the twelve torque ``motor`` actuators become PD servos (``general`` actuators
  with ``gain = Kp`` and ``bias = [0, -Kp, -Kd]``, force range unchanged), so MuJoCo itself applies
  ``tau = clip(Kp (q* - q) - Kd qd, -limit, limit)`` at every physics step and ``ctrl`` is the joint target
  ``q*``. The gains written here are placeholders; the backend sets each env's gains.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from bfc.envs.mujoco_batched.model import load_spec, strip_visual_assets

__all__ = [
    "CONTACT_GEOMS",
    "DEFAULT_POSE",
    "GO1_DIR",
    "JOINT_NAMES",
    "MJCF_PATH",
    "NUM_JOINTS",
    "SCENE_PATH",
    "TORQUE_LIMITS",
    "build_model",
]

GO1_DIR = Path(__file__).resolve().parents[3] / "robots" / "go1"
"""``robots/go1`` of the repository (bfc is installed editable)."""
MJCF_PATH = GO1_DIR / "go1.xml"
"""The robot alone (joint limits are read from it)."""
SCENE_PATH = GO1_DIR / "scene.xml"
"""The robot on a floor: what is simulated."""

LEGS = ("FR", "FL", "RR", "RL")
PARTS = ("hip", "thigh", "calf")
JOINT_NAMES = tuple(f"{leg}_{part}_joint" for leg in LEGS for part in PARTS)
"""The 12 joints in model, actuator and SDK motor order: FR, FL, RR, RL x (hip, thigh, calf)."""
NUM_JOINTS = len(JOINT_NAMES)

DEFAULT_POSE = np.array([-0.1, 0.8, -1.5, 0.1, 0.8, -1.5, -0.1, 1.0, -1.5, 0.1, 1.0, -1.5])
"""The RL default pose (rad), joint order above: hip -0.1 right / +0.1 left, thigh 0.8 front / 1.0 rear, calf -1.5.

It stands at about 0.287 m under Kp = 20, Kd = 0.5; the ``home`` keyframe (0, 0.9, -1.8) sags under Kp = 20
(see ``robots/go1/README.md``)."""

TORQUE_LIMITS = np.array([23.7, 23.7, 35.55] * 4)
"""Actuator force range (N m), joint order above: hip and thigh 23.7, calf 35.55."""

CONTACT_GEOMS = ("trunk", "FR_foot", "FL_foot", "RR_foot", "RL_foot")
"""Geoms with a floor contact sensor, in this order (the only geoms that collide with the floor)."""


def _add_sensors(spec: mujoco.MjSpec) -> None:
    for geom in CONTACT_GEOMS:
        sensor = spec.add_sensor()
        sensor.name = f"{geom}_floor_contact"
        sensor.type = mujoco.mjtSensor.mjSENS_CONTACT
        sensor.objtype = mujoco.mjtObj.mjOBJ_GEOM
        sensor.objname = geom
        sensor.reftype = mujoco.mjtObj.mjOBJ_GEOM
        sensor.refname = "floor"
        sensor.intprm = np.array([1, 1, 1])  # data="found", reduce="mindist", num=1
    for actuator in spec.actuators:
        sensor = spec.add_sensor()
        sensor.name = f"{actuator.name}_torque"
        sensor.type = mujoco.mjtSensor.mjSENS_ACTUATORFRC
        sensor.objtype = mujoco.mjtObj.mjOBJ_ACTUATOR
        sensor.objname = actuator.name


def _to_pd_servos(spec: mujoco.MjSpec, kp: float = 20.0, kd: float = 0.5) -> None:
    for actuator in spec.actuators:
        actuator.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        actuator.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        gain = np.zeros(10)
        gain[0] = kp
        bias = np.zeros(10)
        bias[1], bias[2] = -kp, -kd
        actuator.gainprm = gain
        actuator.biasprm = bias
        actuator.ctrllimited = 0  # ctrl is a joint target; the torque is clipped by forcerange


def build_model(pd_in_physics: bool = True, path: str | Path = SCENE_PATH) -> mujoco.MjModel:
    """Compile the simulated Go1 model (see the module docstring for what differs from the file).

    Args:
        pd_in_physics: Turn the torque motors into PD servos (``ctrl`` = joint target).
        path: The MJCF scene to compile.

    Returns:
        The compiled model; its actuators follow :data:`JOINT_NAMES`.

    Example:
        >>> model = build_model()
        >>> model.nq, model.nv, model.nu, model.ntex
        (19, 18, 12, 0)
    """
    spec = load_spec(path)
    strip_visual_assets(spec)
    _add_sensors(spec)
    if pd_in_physics:
        _to_pd_servos(spec)
    model = spec.compile()
    names = tuple(model.joint(int(model.actuator_trnid[a, 0])).name for a in range(model.nu))
    if names != JOINT_NAMES:
        raise ValueError(f"{path}: actuators drive {names}, expected {JOINT_NAMES}")
    return model
