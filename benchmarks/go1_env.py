"""Throughput of the batched Go1 env next to raw ``mujoco.rollout`` on the same models.

For each N it times ``T`` policy steps of ``Go1VelocityEnv`` (random actions, domain randomisation on, auto-reset)
and one ``mujoco.rollout`` call of ``4 T`` physics steps on the same per-env models, with the same threads and
the same kind of control (random joint targets held for 4 substeps, PD inside MuJoCo's actuators), and prints
env steps/s (policy steps x N per second), physics steps/s of both, and their ratio (target >= 0.5 at N = 512).

    .venv/bin/python benchmarks/go1_env.py            # N = 1, 64, 512 (about a minute on 2 free cores)
    .venv/bin/python benchmarks/go1_env.py --quick    # N = 1, 16
    .venv/bin/python benchmarks/go1_env.py --numpy-pd # also the env with the PD law in NumPy between substeps
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
import torch
from mujoco import rollout

from bfc.envs.go1.env import Go1VelocityEnv
from bfc.envs.go1.model import DEFAULT_POSE

STEPS = {1: 400, 16: 150, 64: 80, 512: 25}
"""Policy steps timed per N."""


def time_env(n: int, steps: int, pd_in_physics: bool = True) -> float:
    """Env steps per second (policy steps x N) over ``steps`` steps after a short warm-up."""
    env = Go1VelocityEnv(num_envs=n, domain_rand=True, pd_in_physics=pd_in_physics)
    generator = torch.Generator().manual_seed(0)
    env.reset(seed=0)
    for _ in range(3):
        env.step(torch.randn(n, 12, generator=generator))
    start = time.perf_counter()
    for _ in range(steps):
        env.step(torch.randn(n, 12, generator=generator))
    elapsed = time.perf_counter() - start
    env.close()
    return n * steps / elapsed


def time_raw_rollout(n: int, steps: int) -> float:
    """Physics steps per second of one rollout call of ``4 steps`` substeps on the env's own models."""
    env = Go1VelocityEnv(num_envs=n, domain_rand=True)
    backend = env.physics
    model = backend.base_model
    initial = np.concatenate([np.zeros((n, 1)), backend.qpos.numpy(), backend.qvel.numpy()], axis=1)
    assert initial.shape[1] == mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    rng = np.random.default_rng(0)
    scale = np.array([0.125, 0.25, 0.25] * 4)
    targets = DEFAULT_POSE + scale * rng.standard_normal((n, steps, 12))
    control = np.repeat(targets, env.decimation, axis=1)  # [N, 4 T, 12]
    nstep = control.shape[1]
    state = np.empty((n, nstep, initial.shape[1]))
    sensors = np.empty((n, nstep, model.nsensordata))
    datas = [mujoco.MjData(model) for _ in range(max(backend.nthread, 1))]
    with rollout.Rollout(nthread=backend.nthread) as pool:
        start = time.perf_counter()
        pool.rollout(backend.models, datas, initial, control, nstep=nstep, state=state, sensordata=sensors)
        elapsed = time.perf_counter() - start
    env.close()
    return n * nstep / elapsed


def main() -> None:
    """Print one row per N."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 1, 16 only")
    parser.add_argument("--numpy-pd", action="store_true", help="also time the env with the PD law in NumPy")
    args = parser.parse_args()
    sizes = (1, 16) if args.quick else (1, 64, 512)
    torch.set_num_threads(1)
    header = f"{'N':>5} {'env steps/s':>12} {'env phys/s':>11} {'rollout phys/s':>15} {'ratio':>6}"
    print(header + (f" {'numpy-PD env steps/s':>21}" if args.numpy_pd else ""))
    for n in sizes:
        steps = STEPS[n]
        env_rate = time_env(n, steps)
        raw = time_raw_rollout(n, steps)
        phys = env_rate * Go1VelocityEnv.decimation
        row = f"{n:>5} {env_rate:>12.0f} {phys:>11.0f} {raw:>15.0f} {phys / raw:>6.2f}"
        if args.numpy_pd:
            row += f" {time_env(n, steps, pd_in_physics=False):>21.0f}"
        print(row, flush=True)


if __name__ == "__main__":
    main()
