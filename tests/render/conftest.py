"""Render fixtures: the OpenGL backend (or a skip), a tiny SB3 HalfCheetah run, a Go1 bundle, tiny fake runs."""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
GO1_RUN = REPO / "results" / "go1" / "velocity" / "exponential" / "seed_1"
"""A committed rsl-rl Go1 velocity run (final/model.pt)."""
TINY_PPO = {
    "algo": "sb3.ppo",
    "timesteps": 64,
    "num_envs": 1,
    "checkpoint_every": 64,
    "eval_episodes": 1,
    "hyperparameters": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
    "policy_kwargs": {"net_arch": [16, 16]},
}
"""One PPO update of 64 steps: a policy file, not a policy."""


@pytest.fixture(scope="session")
def gl() -> Iterator[str]:
    """The OpenGL backend bfc render uses here; skips the test when none creates a context."""
    from bfc.errors import BfcError
    from bfc.render.gl import ensure_gl

    before = {k: os.environ.get(k) for k in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    try:
        backend = ensure_gl()
    except BfcError as e:
        pytest.skip(f"no OpenGL context for MuJoCo's offscreen renderer here: {e.paragraph()}")
    yield backend
    for key, value in before.items():  # the process keeps its GL module; later probes find the same backend
        if value is None:
            os.environ.pop(key, None)
        else:
            os.environ[key] = value


@pytest.fixture(scope="session")
def sb3_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A real SB3 PPO run on Gymnasium's HalfCheetah-v5 (64 steps)."""
    from bfc.train.run import train

    root = tmp_path_factory.mktemp("hc")
    raw = yaml.safe_load((REPO / "specs" / "walkers" / "halfcheetah-exp.yaml").read_text(encoding="utf-8"))
    raw["trainer"] = TINY_PPO
    spec = root / "spec.yaml"
    spec.write_text(yaml.safe_dump(raw), encoding="utf-8")
    cwd = Path.cwd()
    os.chdir(root)  # MuJoCo's log file lands here, not in the repo
    try:
        return train(spec, out=root / "run", seed=0).root
    finally:
        os.chdir(cwd)


def committed_bundle() -> Path | None:
    """The first bundle committed under results/go1/deploy-sim/ (``exponential/bundle``), or None."""
    found = sorted((REPO / "results" / "go1" / "deploy-sim").glob("*/bundle/manifest.json"))
    return found[0].parent if found else None


@pytest.fixture(scope="session")
def go1_bundle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A committed Go1 bundle, else the committed Go1 run exported (ONNX only) into a temp directory."""
    bundle = committed_bundle()
    if bundle is not None:
        return bundle
    if not (GO1_RUN / "final" / "model.pt").is_file():
        pytest.skip(f"neither a committed bundle under results/go1/deploy-sim/ nor {GO1_RUN}")
    from bfc.deploy.export import export_run

    return export_run(GO1_RUN, out_dir=tmp_path_factory.mktemp("go1") / "bundle", formats=("onnx",))


def fake_run(root: Path, algo: str, env_id: str, policy: str | None) -> Path:
    """A run directory with run.json, a lock for ``env_id`` (the committed Go1 run's, re-hashed) and, if named,
    an empty-but-present policy file: enough for the checks before anything is loaded."""
    from bfc.compiler.lock import read_lock, write_lock

    root.mkdir(parents=True)
    resolved = read_lock(GO1_RUN / "lock.json")
    write_lock(resolved.model_copy(update={"env": resolved.env.model_copy(update={"id": env_id})}), root / "lock.json")
    info = {"env_id": env_id, "trainer": {"algo": algo}, "status": "running", "shaping": True}
    (root / "run.json").write_text(json.dumps(info), encoding="utf-8")
    if policy is not None:
        (root / policy).parent.mkdir(parents=True, exist_ok=True)
        (root / policy).write_bytes(b"x")
    return root
