"""One batched MuJoCo env base: any MJCF plus a task becomes a :class:`~bfc.envs.batched.BatchedEnv`.

Modules, one job each (none is imported here, so importing the package costs nothing and needs no MuJoCo):

- :mod:`~bfc.envs.mujoco_batched.backend`: what the env needs from a physics backend (:class:`StateBackend`:
  ``N`` states as torch views, reset, overwrite velocities) and how backends are named;
- :mod:`~bfc.envs.mujoco_batched.batch_cpu`: :class:`BatchBackend`, ``N`` copies of one model stepped by
  ``mujoco.batch.Batch`` in C threads, exactly ``mj_step`` per env (warm start carried, derived fields bound);
- :mod:`~bfc.envs.mujoco_batched.rollout_cpu`: :class:`RolloutBackend`, one ``MjModel`` per env stepped by
  ``mujoco.rollout`` (states and sensors of every substep; zero warm start per call);
- :mod:`~bfc.envs.mujoco_batched.warp`: :class:`WarpBackend`, one batched mujoco-warp model on a torch device;
- :mod:`~bfc.envs.mujoco_batched.model`: compiling an MJCF through ``mujoco.MjSpec`` with the edits envs share;
- :mod:`~bfc.envs.mujoco_batched.randomization`: domain randomisation of model fields per env;
- :mod:`~bfc.envs.mujoco_batched.env`: :class:`MujocoBatchedEnv`, the step / auto-reset / time-out / divergence
  loop; a task supplies observation, reward, termination and reset through its hooks.

Users: the Go1 envs (:mod:`bfc.envs.go1`, rollout and warp backends, PD servos, commands, pushes) and the
Gymnasium v5 walkers (:mod:`bfc.envs.walkers`, batch and warp backends).
"""
