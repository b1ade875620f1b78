"""Helpers of the Go1 tests: the bundled velocity spec, made runnable from a temporary directory."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

VELOCITY_SPEC = Path(__file__).resolve().parents[3] / "specs" / "go1" / "velocity-exp.yaml"


def tiny_velocity_spec(
    tmp_path: Path,
    num_envs: int,
    steps_per_env: int,
    iterations: int,
    hidden: int = 32,
    env_kwargs: dict[str, Any] | None = None,
    hyperparameters: dict[str, Any] | None = None,
    env_id: str | None = None,
) -> Path:
    """The bundled velocity spec with a tiny rsl-rl trainer (one hidden layer, a checkpoint per iteration).

    Written to ``tmp_path``; the robot paths become absolute, so the copy resolves the same bounds as the bundle.
    ``env_id`` swaps the task (``bfc/Go1-Angle``, ``bfc/Go1-Jump``) with its default commands and rewards.
    """
    raw = yaml.safe_load(VELOCITY_SPEC.read_text(encoding="utf-8"))
    raw["robot"] = [str((VELOCITY_SPEC.parent / p).resolve()) for p in raw["robot"]]
    if env_id is not None:
        raw["env"] = {"id": env_id, "num_envs": raw["env"]["num_envs"]}
    if env_kwargs:
        raw["env"]["kwargs"] = env_kwargs
    raw["trainer"] = {
        "algo": "rsl_rl.ppo",
        "num_envs": num_envs,
        "timesteps": iterations * num_envs * steps_per_env,
        "checkpoint_every": num_envs * steps_per_env,
        "hyperparameters": {
            "num_steps_per_env": steps_per_env,
            "actor": {"hidden_dims": [hidden]},
            "critic": {"hidden_dims": [hidden]},
            **(hyperparameters or {}),
        },
    }
    spec = tmp_path / VELOCITY_SPEC.name
    spec.write_text(yaml.safe_dump(raw), encoding="utf-8")
    return spec
