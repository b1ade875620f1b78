"""Batched Unitree Go1 envs (velocity, angle and jump tasks) implementing :class:`bfc.envs.batched.BatchedEnv`.

Control: 50 Hz policy (``dt = 0.02 s``) over 200 Hz physics (decimation 4 at 0.005 s). The action ``a``
sets joint targets ``q* = q_default + 0.25 * a`` (hip joints 0.5 x that, 0.125 rad per unit), held for the
4 physics steps, at each of which the backend applies ``tau = clip(s (Kp (q* - q) - Kd qd), +-limit)``
(Kp 20, Kd 0.5, motor strength ``s`` 1 unless randomised; limits 23.7 / 23.7 / 35.55 N m).

**Action clipping**: actions are clipped to ``+-clip_actions``, default 100 as in legged_gym (not +-1):
with +-1 the targets could only move 0.25 rad from the default pose, far inside every joint limit, so a
joint-limit barrier would have nothing to do. Pass ``clip_actions=1.0`` for a policy whose outputs are
bounded to [-1, 1] (the Gymnasium view's action space is [-1, 1] either way).

Observation (45 entries, names in :data:`OBS_NAMES` and per task in ``OBS_NAMES_BY_TASK``; the groups are
:data:`OBS_GROUPS`, published in :meth:`Go1Env.bfc_env_info`, which the deploy exporter reads)::

    [0:3]   base angular velocity, body frame (IMU gyro)      x 0.25
    [3:6]   projected gravity (unit, body frame)               x 1
    [6:9]   command (task-specific, 3 entries)                 x 1
    [9:21]  joint positions minus the default pose             x 1
    [21:33] joint velocities                                   x 0.05
    [33:45] last (clipped) action                              x 1

Joint order everywhere: FR, FL, RR, RL x (hip, thigh, calf) (the model's and the SDK's motor order).

Episodes last 20 s (1000 steps; a time-out is ``truncated``, not ``terminated``) and end (``terminated``)
when the trunk touches the floor during any physics substep or ``|roll| > 1`` or ``|pitch| > 1`` rad.
Finished envs are reset inside :meth:`Go1Env.step`; ``final_obs`` is the observation reached before that.

Logged per step (``BatchedStep.log``, each ``[N]``): ``reward/<term>`` (weighted, dt-scaled task terms;
they sum to ``reward``), ``energy`` = ``sum_k sum_j tau_kj * (q_(k+1)j - q_kj)`` over the 4 substeps ``k``,
the mechanical work of the joint torques (J; equals ``physics_dt * sum tau * qd`` with MuJoCo's Euler
integrator), ``energy_abs`` = the same with ``|tau_kj * dq_kj|``, and ``physics/diverged`` (1.0 where the
physics state turned non-finite, which ends that episode: see :mod:`bfc.envs.mujoco_batched.env`).

Randomness: one ``torch.Generator`` per env object, seeded by ``reset(seed)`` (seed 0 at construction).
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import torch

from bfc.envs.batched import BatchedStep
from bfc.envs.go1.backends import resolve_backend
from bfc.envs.go1.model import DEFAULT_POSE, JOINT_NAMES, NUM_JOINTS, SCENE_PATH
from bfc.envs.go1.physics import PhysicsBackend, PhysicsParams, PhysicsStep
from bfc.envs.go1.randomization import DomainRandConfig, nominal_params, sample_params
from bfc.envs.go1.rotations import quat_rotate_inverse, roll_pitch
from bfc.envs.go1.tasks import Go1State, Task, angle_task, jump_task, velocity_task
from bfc.envs.mujoco_batched.env import MujocoBatchedEnv, TaskStep
from bfc.errors import BfcSpecError
from bfc.robot.env_info import EnvInfo, JointSlot, tile_obs_groups

__all__ = [
    "OBS_GROUPS",
    "OBS_NAMES",
    "OBS_NAMES_BY_TASK",
    "PRIVILEGED_OBS_NAMES",
    "Go1AngleEnv",
    "Go1Env",
    "Go1JumpEnv",
    "Go1VelocityEnv",
    "obs_names",
]

OBS_SCALE_ANG_VEL = 0.25
OBS_SCALE_JOINT_VEL = 0.05
ACTION_SCALE = 0.25
HIP_ACTION_FACTOR = 0.5
INIT_HEIGHT = 0.35
"""Trunk height at reset (m): the feet of the default pose start 1.5 to 2.5 cm above the floor."""
PRIVILEGED_LIN_VEL_SCALE = 2.0
"""Scale of the body velocity in :meth:`Go1Env.privileged_obs` (legged_gym's ``lin_vel`` observation scale)."""
PRIVILEGED_OBS_NAMES = ("lin_vel_x", "lin_vel_y", "lin_vel_z", "base_height", "FR_contact", "FL_contact", "RR_contact",
                        "RL_contact", "friction", "added_mass")  # fmt: skip
"""Entries of :meth:`Go1Env.privileged_obs`."""
TILT_LIMIT = 1.0
"""``|roll|`` or ``|pitch|`` beyond this (rad) terminates."""

_SHORT = tuple(name.removesuffix("_joint") for name in JOINT_NAMES)


OBS_GROUPS = tile_obs_groups(
    ("base_ang_vel", 3),
    ("projected_gravity", 3),
    ("command", 3),
    ("joint_pos", NUM_JOINTS),
    ("joint_vel", NUM_JOINTS),
    ("last_action", NUM_JOINTS),
)
"""The observation's groups in order; :meth:`Go1Env._observe` concatenates its blocks in this order."""
_GROUP = {g.name: g for g in OBS_GROUPS}
OBS_JOINT_POS = _GROUP["joint_pos"].start
"""Index of the first joint position in the observation (9)."""
OBS_JOINT_VEL = _GROUP["joint_vel"].start
"""Index of the first joint velocity in the observation (21)."""


def obs_names(command_names: tuple[str, str, str]) -> tuple[str, ...]:
    """The 45 observation names for a task's command names, group by group (:data:`OBS_GROUPS`)."""
    blocks = {
        "base_ang_vel": ("ang_vel_x", "ang_vel_y", "ang_vel_z"),
        "projected_gravity": ("gravity_x", "gravity_y", "gravity_z"),
        "command": tuple(f"cmd_{c}" for c in command_names),
        "joint_pos": tuple(f"{j}_pos" for j in _SHORT),
        "joint_vel": tuple(f"{j}_vel" for j in _SHORT),
        "last_action": tuple(f"{j}_action" for j in _SHORT),
    }
    return tuple(name for g in OBS_GROUPS for name in blocks[g.name])


OBS_NAMES = obs_names(("vx", "vy", "yaw_rate"))
"""Observation names of the velocity task (the other tasks differ in the three ``cmd_`` entries only)."""
OBS_NAMES_BY_TASK = {
    "velocity": OBS_NAMES,
    "angle": obs_names(("roll", "pitch", "yaw_rate")),
    "jump": obs_names(("height", "unused_1", "unused_2")),
}


def _body_lin_vel(qpos: torch.Tensor, qvel: torch.Tensor) -> torch.Tensor:
    """Trunk linear velocity in the body frame (m/s). Shapes: ``[n, 19]``, ``[n, 18]`` -> ``[n, 3]``."""
    return quat_rotate_inverse(qpos[:, 3:7], qvel[:, 0:3])


def _per_group(values: dict[str, float]) -> list[float]:
    """One value per observation entry: ``values[group]`` over each group (0 for groups not named)."""
    return [values.get(g.name, 0.0) for g in OBS_GROUPS for _ in range(g.size)]


class Go1Env(MujocoBatchedEnv):
    """``N`` Go1s doing one :class:`~bfc.envs.go1.tasks.Task` (see the module docstring for the MDP).

    The step loop (time-out, divergence, auto-reset, ``final_obs``) is the shared
    :class:`~bfc.envs.mujoco_batched.env.MujocoBatchedEnv`'s; this class is the Go1's task: PD targets from
    actions, observation, reward terms, termination, commands, pushes and domain randomisation.

    Args:
        num_envs: Number of envs ``N``.
        device: Torch device of every tensor in and out (the ``mujoco`` backend simulates on the CPU regardless;
            ``warp`` simulates on this device).
        task: Commands and reward terms (the subclasses pass theirs).
        domain_rand: Randomise physics, initial joints, pushes and observation noise (training); ``False``
            is the evaluation setting. Default: ``not eval_mode``.
        eval_mode: Shorthand for ``domain_rand=False``.
        obs_noise: Override whether observation noise is added (default: ``domain_rand``).
        pushes: Override whether pushes happen (default: ``domain_rand``).
        kp: PD stiffness (N m / rad).
        kd: PD damping (N m s / rad).
        clip_actions: Actions are clipped to ``[-clip_actions, clip_actions]`` (legged_gym: 100).
        episode_length_s: Time-out (s).
        dr_config: Randomisation ranges.
        backend: ``"mujoco"`` (default: :class:`~bfc.envs.go1.physics.MujocoCpuBackend`, C threads on the
            CPU), ``"warp"`` (:class:`~bfc.envs.go1.physics_warp.WarpBackend`, mujoco-warp on ``device``), or a
            :class:`~bfc.envs.go1.physics.PhysicsBackend` for ``N`` envs.
        nthread: Threads of the ``mujoco`` backend.
        pd_in_physics: PD law inside MuJoCo (default) or in NumPy between substeps (``mujoco`` backend only).
    """

    num_obs = sum(g.size for g in OBS_GROUPS)  # 45
    num_actions = NUM_JOINTS
    decimation = 4
    env_id = "bfc/Go1"

    def __init__(
        self,
        num_envs: int = 16,
        device: str | torch.device = "cpu",
        *,
        task: Task | None = None,
        domain_rand: bool | None = None,
        eval_mode: bool = False,
        obs_noise: bool | None = None,
        pushes: bool | None = None,
        kp: float = 20.0,
        kd: float = 0.5,
        clip_actions: float = 100.0,
        episode_length_s: float = 20.0,
        dr_config: DomainRandConfig | None = None,
        backend: str | PhysicsBackend = "mujoco",
        nthread: int | None = None,
        pd_in_physics: bool = True,
    ) -> None:
        self.task = task if task is not None else velocity_task()
        self.domain_rand = (not eval_mode) if domain_rand is None else bool(domain_rand)
        self.obs_noise = self.domain_rand if obs_noise is None else bool(obs_noise)
        self.pushes = self.domain_rand if pushes is None else bool(pushes)
        self.kp, self.kd = float(kp), float(kd)
        self.clip_actions = float(clip_actions)
        self.dr = dr_config or DomainRandConfig()
        if backend == "warp" and not pd_in_physics:
            raise BfcSpecError(
                "pd_in_physics: false (the NumPy PD reference path) exists on the mujoco backend only",
                field="env.kwargs.pd_in_physics",
                fix="drop pd_in_physics, or use backend: mujoco",
            )
        physics = resolve_backend(
            backend, num_envs, torch.device(device), kp=kp, kd=kd, nthread=nthread, pd_in_physics=pd_in_physics
        )
        dt = self.decimation * physics.physics_dt
        super().__init__(num_envs, device, physics, self.decimation, math.ceil(episode_length_s / dt - 1e-9))
        self.obs_names = obs_names(self.task.command_names)
        self._resample_steps = max(1, round(self.task.resample_time_s / self.dt))
        self._push_steps = max(1, round(self.dr.push_interval_s / self.dt))

        dev, n = self.device, num_envs
        self.default_joint_pos = torch.tensor(DEFAULT_POSE, dtype=torch.float32, device=dev)
        scale = torch.full((NUM_JOINTS,), ACTION_SCALE, device=dev)
        scale[0::3] *= HIP_ACTION_FACTOR
        self.action_scale = scale
        """Radians of joint target per action unit. Shape: ``[12]``."""
        self.obs_scales = torch.tensor(
            _per_group(
                {
                    "base_ang_vel": OBS_SCALE_ANG_VEL,
                    "projected_gravity": 1.0,
                    "command": 1.0,
                    "joint_pos": 1.0,
                    "joint_vel": OBS_SCALE_JOINT_VEL,
                    "last_action": 1.0,
                }
            ),
            device=dev,
        )
        """Scale of each observation entry. Shape: ``[45]``."""
        d = self.dr
        self.noise_scales = torch.tensor(
            _per_group(
                {
                    "base_ang_vel": d.noise_ang_vel * OBS_SCALE_ANG_VEL,
                    "projected_gravity": d.noise_gravity,
                    "joint_pos": d.noise_joint_pos,
                    "joint_vel": d.noise_joint_vel * OBS_SCALE_JOINT_VEL,
                }
            ),
            device=dev,
        )
        """Half-width of the uniform noise on each observation entry (applied when ``obs_noise``). Shape: ``[45]``."""

        self.commands = torch.zeros(n, 3, device=dev)
        self.actions = torch.zeros(n, NUM_JOINTS, device=dev)
        self.last_joint_vel = torch.zeros(n, NUM_JOINTS, device=dev)
        self.feet_air_time = torch.zeros(n, 4, device=dev)
        self.last_feet_contact = torch.zeros(n, 4, dtype=torch.bool, device=dev)
        self.params: PhysicsParams = nominal_params(n, self.kp, self.kd, dev)
        """The physical parameters each env currently runs with."""
        self._gravity = torch.tensor([[0.0, 0.0, -1.0]], device=dev)
        self._fixed_commands: torch.Tensor | None = None
        self._reset_envs(self._all)

    # -- state ------------------------------------------------------------------------------------------------
    def _state(self, ids: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Copies of the physics state on the env's device (a backend's state may be a live view).

        Shapes: ``[n, 19]``, ``[n, 18]``.
        """
        qpos, qvel = self.physics.qpos, self.physics.qvel
        if ids is not None:
            rows = ids.to(self._physics_device)
            qpos, qvel = qpos[rows], qvel[rows]
        return (
            qpos.to(self.device, torch.float32, copy=True),
            qvel.to(self.device, torch.float32, copy=True),
        )

    def _observe(self, ids: torch.Tensor | None = None) -> torch.Tensor:
        """Observations of envs ``ids`` (all when ``None``), noise included when on. Shape: ``[n, 45]``."""
        qpos, qvel = self._state(ids)
        sel = slice(None) if ids is None else ids
        blocks = {
            "base_ang_vel": qvel[:, 3:6],
            "projected_gravity": quat_rotate_inverse(qpos[:, 3:7], self._gravity_dir(qpos.shape[0])),
            "command": self.commands[sel],
            "joint_pos": qpos[:, 7:] - self.default_joint_pos,
            "joint_vel": qvel[:, 6:],
            "last_action": self.actions[sel],
        }
        obs = torch.cat([blocks[g.name] for g in OBS_GROUPS], dim=1)  # in the published order
        obs = obs * self.obs_scales
        if self.obs_noise:
            noise = 2.0 * torch.rand(obs.shape, generator=self.generator, device=self.device) - 1.0
            obs = obs + noise * self.noise_scales
        return obs

    def _gravity_dir(self, n: int) -> torch.Tensor:
        return self._gravity.expand(n, 3)

    def privileged_obs(self) -> torch.Tensor:
        """Ground truth for an asymmetric critic (rsl-rl group ``"privileged"``), never part of the policy's input.

        A real Go1 measures none of it directly, so the actor (and a deploy bundle) does without; a critic that
        sees it predicts the tracking reward, and so the advantage, much better than one that must infer the
        body's velocity from joint states (Isaac Lab's and legged_gym's privileged critics do the same).
        Entries (:data:`PRIVILEGED_OBS_NAMES`): body-frame linear velocity x 2 (legged_gym's scale), trunk height
        above the floor, the four feet's contact flags, floor friction and added trunk mass. Shape: ``[N, 10]``.
        """
        qpos, qvel = self._state()
        return torch.cat(
            [
                PRIVILEGED_LIN_VEL_SCALE * _body_lin_vel(qpos, qvel),
                qpos[:, 2:3],
                self.last_feet_contact.to(torch.float32),
                self.params.friction.to(self.device, torch.float32).reshape(-1, 1),
                self.params.added_mass.to(self.device, torch.float32).reshape(-1, 1),
            ],
            dim=1,
        )

    def base_lin_vel(self) -> torch.Tensor:
        """Trunk linear velocity in the body frame (m/s), as the reward terms see it. Shape: ``[N, 3]``."""
        return _body_lin_vel(*self._state())

    def base_roll_pitch(self) -> torch.Tensor:
        """Trunk roll and pitch (ZYX Euler angles, rad), what the angle task's commands set. Shape: ``[N, 2]``."""
        qpos, _ = self._state()
        return torch.stack(roll_pitch(qpos[:, 3:7]), dim=1)

    def base_height(self) -> torch.Tensor:
        """Trunk height above the (flat) floor (m), what the jump task's command sets. Shape: ``[N]``."""
        qpos, _ = self._state()
        return qpos[:, 2].clone()

    # -- commands ---------------------------------------------------------------------------------------------
    def fix_commands(self, commands: torch.Tensor | None) -> None:
        """Hold every env's command at ``commands`` (evaluation protocols); ``None`` resumes sampling.

        The commands apply at once (the next observation carries them) and survive resets and the periodic
        resampling. Args: ``commands`` of shape ``[N, 3]`` or ``[3]`` (then the same for every env).
        """
        if commands is None:
            self._fixed_commands = None
            return
        fixed = torch.as_tensor(commands, dtype=torch.float32, device=self.device).expand(self.num_envs, 3).clone()
        self._fixed_commands = fixed
        self.commands[:] = fixed

    def _new_commands(self, ids: torch.Tensor) -> torch.Tensor:
        """Commands for envs ``ids``: the fixed ones when :meth:`fix_commands` set them, else a fresh draw."""
        if self._fixed_commands is not None:
            return self._fixed_commands[ids]
        return self.task.sample_commands(int(ids.numel()), self.generator, self.device)

    # -- resets -----------------------------------------------------------------------------------------------
    def _reset_task(self, ids: torch.Tensor) -> None:
        n = int(ids.numel())
        dev = self.device
        if self.domain_rand:
            params = sample_params(n, self.dr, self.kp, self.kd, self.generator, dev)
            offset = self.dr.init_joint_offset
            joints = self.default_joint_pos + offset * (
                2.0 * torch.rand(n, NUM_JOINTS, generator=self.generator, device=dev) - 1.0
            )
        else:
            params = nominal_params(n, self.kp, self.kd, dev)
            joints = self.default_joint_pos.expand(n, NUM_JOINTS)
        self.physics.set_params(ids, params)
        for f in dataclasses.fields(PhysicsParams):
            getattr(self.params, f.name)[ids] = getattr(params, f.name)
        phys = {"dtype": self._physics_dtype, "device": self._physics_device}
        qpos = torch.zeros(n, self.physics.nq, **phys)
        qpos[:, 2] = INIT_HEIGHT
        qpos[:, 3] = 1.0
        qpos[:, 7:] = joints.to(**phys)
        self.physics.reset(ids, qpos, torch.zeros(n, self.physics.nv, **phys))
        self.commands[ids] = self._new_commands(ids)
        self.actions[ids] = 0.0
        self.last_joint_vel[ids] = 0.0
        self.feet_air_time[ids] = 0.0
        self.last_feet_contact[ids] = False

    # -- stepping (hooks of MujocoBatchedEnv.step) ------------------------------------------------------------
    def step(self, actions: torch.Tensor) -> BatchedStep:
        """Advance one control period (4 physics steps).

        Args:
            actions: Shape ``[N, 12]``; clipped to ``+-clip_actions``.

        Returns:
            The step (see :class:`bfc.envs.batched.BatchedStep`); ``log`` holds ``reward/<term>``, ``energy``,
            ``energy_abs`` and ``physics/diverged``, each ``[N]``.
        """
        return super().step(actions)

    def _prepare_actions(self, actions: torch.Tensor) -> torch.Tensor:
        return torch.clamp(actions.to(self.device, torch.float32), -self.clip_actions, self.clip_actions)

    def _physics_step(self, actions: torch.Tensor) -> PhysicsStep:
        q_target = self.default_joint_pos + self.action_scale * actions
        return self.physics.step(q_target.to(self._physics_device, self._physics_dtype), self.decimation)

    def _evaluate(self, actions: torch.Tensor, phys: PhysicsStep) -> TaskStep:
        dev = self.device
        qpos, qvel = self._state()
        quat = qpos[:, 3:7]
        joint_vel = qvel[:, 6:]
        contacts = phys.contacts.to(dev).any(dim=0)  # [N, 5]: any of the substeps
        trunk_contact, feet_contact = contacts[:, 0], contacts[:, 1:]
        contact_filt = feet_contact | self.last_feet_contact  # legged_gym's feet air time bookkeeping
        first_contact = (self.feet_air_time > 0.0) & contact_filt
        self.feet_air_time += self.dt
        air_time = self.feet_air_time.clone()
        self.feet_air_time *= ~contact_filt
        self.last_feet_contact = feet_contact

        work = phys.joint_torque * (phys.joint_pos[1:] - phys.joint_pos[:-1])  # [S, N, 12], the backend's dtype
        energy = work.sum(dim=(0, 2)).to(dev, torch.float32)
        energy_abs = work.abs().sum(dim=(0, 2)).to(dev, torch.float32)

        state = Go1State(
            dt=self.dt,
            base_height=qpos[:, 2],
            base_lin_vel=_body_lin_vel(qpos, qvel),
            base_ang_vel=qvel[:, 3:6],
            projected_gravity=quat_rotate_inverse(quat, self._gravity_dir(self.num_envs)),
            joint_pos=qpos[:, 7:],
            joint_vel=joint_vel,
            last_joint_vel=self.last_joint_vel,
            joint_torque=phys.joint_torque[-1].to(dev, torch.float32),
            actions=actions,
            last_actions=self.actions,
            commands=self.commands,
            trunk_contact=trunk_contact,
            feet_first_contact=first_contact,
            feet_air_time=air_time,
        )
        reward, terms = self.task.reward(state)
        roll, pitch = roll_pitch(quat)
        terminated = trunk_contact | (roll.abs() > TILT_LIMIT) | (pitch.abs() > TILT_LIMIT)
        self.actions = actions
        self.last_joint_vel = joint_vel
        log = {f"reward/{name}": value for name, value in terms.items()}
        log["energy"] = energy
        log["energy_abs"] = energy_abs
        return TaskStep(reward=reward, terminated=terminated, log=log)

    def _after_evaluate(self, done: torch.Tensor) -> None:
        running = ~done
        resample = torch.nonzero(running & (self.episode_length_buf % self._resample_steps == 0)).flatten()
        if resample.numel():
            self.commands[resample] = self._new_commands(resample)
        if self.pushes:
            self._push(torch.nonzero(running & (self.episode_length_buf % self._push_steps == 0)).flatten())

    def _push(self, ids: torch.Tensor) -> None:
        """Set the base x, y velocity of envs ``ids`` to a uniform draw in ``+-push_velocity`` (m/s)."""
        n = int(ids.numel())
        if n == 0:
            return
        rows = ids.to(self._physics_device)
        qvel = self.physics.qvel[rows].clone()
        kick = (2.0 * torch.rand(n, 2, generator=self.generator, device=self.device) - 1.0) * self.dr.push_velocity
        qvel[:, 0:2] = kick.to(self._physics_device, self._physics_dtype)
        self.physics.set_qvel(ids, qvel)

    # -- bfc ---------------------------------------------------------------------------------------------------
    def nominal_obs(self) -> torch.Tensor:
        """The noise-free observation at rest in the default pose, level, zero command and action. Shape: ``[45]``."""
        obs = torch.zeros(self.num_obs, device=self.device)
        obs[_GROUP["projected_gravity"].start + 2] = -1.0  # gravity straight down the body z axis
        return obs

    def bfc_env_info(self) -> EnvInfo:
        """Observation layout and joint limits for bfc's resolver.

        Joint ``j``'s slot: ``obs[9 + j] = 1.0 * (q_j - q_default_j)``, ``obs[21 + j] = 0.05 * qd_j``. The
        description is the MJCF's (``robots/go1/scene.xml``: Menagerie joint ranges) with the default pose as
        the nominal pose. ``reset_obs`` is :meth:`nominal_obs`; ``obs_groups`` is :data:`OBS_GROUPS`.
        """
        from bfc.robot import load_mjcf

        description = load_mjcf(SCENE_PATH)
        by_name = {j.name: j for j in description.joints}
        joints = []
        slots = {}
        for j, name in enumerate(JOINT_NAMES):
            joints.append(
                dataclasses.replace(
                    by_name[name],
                    nominal=float(DEFAULT_POSE[j]),
                    obs_index=OBS_JOINT_POS + j,
                    obs_vel_index=OBS_JOINT_VEL + j,
                )
            )
            slots[name] = JointSlot(
                obs_index=OBS_JOINT_POS + j,
                obs_vel_index=OBS_JOINT_VEL + j,
                offset=float(DEFAULT_POSE[j]),
                scale=1.0,
                vel_scale=OBS_SCALE_JOINT_VEL,
            )
        description = dataclasses.replace(
            description,
            joints=tuple(joints),
            nominal_source="Go1Env default pose (hip -0.1 right / +0.1 left, thigh 0.8 front / 1.0 rear, calf -1.5)",
        )
        return EnvInfo(
            env_id=self.env_id,
            obs_dim=self.num_obs,
            dt=self.dt,
            dt_source=f"Go1Env.dt (decimation {self.decimation} x {self.physics.physics_dt} s physics)",
            joints=slots,
            description=description,
            obs_names=self.obs_names,
            reset_obs=tuple(float(v) for v in self.nominal_obs()),
            obs_groups=OBS_GROUPS,
        )


class Go1VelocityEnv(Go1Env):
    """Velocity tracking (``bfc/Go1-Velocity``): commands ``(vx, vy, yaw_rate)``; see :func:`velocity_task`.

    Example:
        >>> env = Go1VelocityEnv(num_envs=2, domain_rand=False)
        >>> out = env.step(torch.zeros(2, 12))
        >>> tuple(out.obs.shape), sorted(out.log)[:2]
        ((2, 45), ['energy', 'energy_abs'])
        >>> env.close()
    """

    env_id = "bfc/Go1-Velocity"
    bfc_tracking_protocol = {
        "quantity": "forward_velocity",
        "commands": ((0.5, 0.0, 0.0), (1.0, 0.0, 0.0)),
        "settle_s": 2.0,
        "duration_s": 10.0,
    }
    """``bfc evaluate`` measures tracking at these fixed commands (see :mod:`bfc.evaluate.tracking`)."""

    def __init__(
        self,
        num_envs: int = 16,
        device: str | torch.device = "cpu",
        *,
        lin_vel_x: tuple[float, float] = (-1.0, 1.0),
        lin_vel_y: tuple[float, float] = (-0.5, 0.5),
        ang_vel_yaw: tuple[float, float] = (-1.0, 1.0),
        resample_time_s: float = 4.0,
        reward_scales: dict[str, float] | None = None,
        reward_params: dict[str, dict[str, float]] | None = None,
        **kwargs: Any,
    ) -> None:
        task = velocity_task(lin_vel_x, lin_vel_y, ang_vel_yaw, resample_time_s, reward_scales, reward_params)
        super().__init__(num_envs, device, task=task, **kwargs)


class Go1AngleEnv(Go1Env):
    """Angle tracking (``bfc/Go1-Angle``): commands ``(roll, pitch, yaw_rate)``; see :func:`angle_task`."""

    env_id = "bfc/Go1-Angle"
    bfc_tracking_protocol = {
        "quantity": "attitude",
        "commands": ((0.2, 0.0, 0.0), (0.0, 0.2, 0.0)),
        "settle_s": 2.0,
        "duration_s": 10.0,
        "tolerance": 0.05,
    }
    """``bfc evaluate`` holds a 0.2 rad roll and a 0.2 rad pitch (yaw rate 0); tracking within 0.05 rad (a level
    stance is 0.2 rad off: it does not track)."""

    def __init__(
        self,
        num_envs: int = 16,
        device: str | torch.device = "cpu",
        *,
        roll: tuple[float, float] = (-0.3, 0.3),
        pitch: tuple[float, float] = (-0.3, 0.3),
        ang_vel_yaw: tuple[float, float] = (-1.0, 1.0),
        resample_time_s: float = 4.0,
        reward_scales: dict[str, float] | None = None,
        reward_params: dict[str, dict[str, float]] | None = None,
        **kwargs: Any,
    ) -> None:
        task = angle_task(roll, pitch, ang_vel_yaw, resample_time_s, reward_scales, reward_params)
        super().__init__(num_envs, device, task=task, **kwargs)


class Go1JumpEnv(Go1Env):
    """Jumping (``bfc/Go1-Jump``): a commanded trunk height; see :func:`jump_task`."""

    env_id = "bfc/Go1-Jump"
    bfc_tracking_protocol = {
        "quantity": "height",
        "commands": ((0.33, 0.0, 0.0), (0.38, 0.0, 0.0)),
        "settle_s": 2.0,
        "duration_s": 10.0,
        "tolerance": 0.03,
    }
    """``bfc evaluate`` holds trunk heights of 0.33 and 0.38 m; tracking within 0.03 m (mean ``|z - c|``). The
    default stance settles at 0.28 m, so a policy that only stands tracks neither (an untrained one at 0.30 m
    with 0.05 m did)."""

    def __init__(
        self,
        num_envs: int = 16,
        device: str | torch.device = "cpu",
        *,
        height: tuple[float, float] = (0.27, 0.45),
        resample_time_s: float = 4.0,
        reward_scales: dict[str, float] | None = None,
        reward_params: dict[str, dict[str, float]] | None = None,
        **kwargs: Any,
    ) -> None:
        task = jump_task(height, resample_time_s, reward_scales, reward_params)
        super().__init__(num_envs, device, task=task, **kwargs)
