"""``bfc export``: a trained rsl-rl Go1 run -> a deploy bundle (TorchScript + ONNX policy and ``manifest.json``).

The actor is rebuilt with rsl-rl's own classes from the run's trainer config and checkpoint, and exported with
rsl-rl's exporter modules (``MLPModel.as_jit()`` / ``as_onnx()``: normaliser, MLP, deterministic output; the
mean action). The observation normaliser ``(x - mean) / (std + eps)`` is then folded into the first linear
layer (``W' = W / (std + eps)``, ``b' = b - W' mean``), so both files take raw observations and the deploy side
has no normaliser state to get wrong. ONNX is written by the TorchScript-based exporter (``dynamo=False``,
opset 18, as rsl-rl's ``export_policy_to_onnx``), with a dynamic batch axis.

Every file is written to a temp file beside it and renamed; ``manifest.json`` is written last and carries the
sha256 of the policy files and the ``digest`` of its own content (which includes them), so a bundle with a
manifest is complete, and an edit to any of its files is refused at deploy time.
"""

from __future__ import annotations

import copy
import time
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from bfc import __version__
from bfc.deploy.manifest import (
    MANIFEST_NAME,
    OBS_SOURCES,
    SDK_MOTOR_ORDER,
    ActionLayout,
    BarrierManifest,
    ControlSpec,
    Manifest,
    ObsGroup,
    ObsLayout,
    PDGains,
    PolicyFile,
    RunSource,
    sha256_file,
)
from bfc.errors import BfcError
from bfc.store.atomic import durable_save

if TYPE_CHECKING:
    from bfc.compiler.resolved import ResolvedSpec
    from bfc.robot.env_info import EnvInfo

__all__ = ["FORMATS", "ONNX_OPSET", "export_run", "load_actor"]

FORMATS = ("torchscript", "onnx")
ONNX_OPSET = 18
"""rsl-rl's export opset; onnxruntime 1.31 runs it."""
_FILES = {"torchscript": "policy.pt", "onnx": "policy.onnx"}
_FOLD_TOLERANCE = 1e-4


def load_actor(run_dir: str | Path, checkpoint: str | Path | None = None) -> tuple[Any, dict[str, Any], Path]:
    """Rebuild a run's rsl-rl actor (normaliser included) from its trainer config and checkpoint.

    Args:
        run_dir: The run directory.
        checkpoint: A checkpoint file (default: ``final/model.pt``, else the latest checkpoint).

    Returns:
        The actor (an rsl-rl ``MLPModel`` in eval mode, CPU), the run's ``run.json`` and the checkpoint path.

    Raises:
        BfcError: Not an rsl-rl run, an actor class other than ``MLPModel``, or an unreadable checkpoint.
    """
    import torch
    from rsl_rl.models import MLPModel
    from rsl_rl.utils import resolve_class
    from tensordict import TensorDict

    from bfc.compiler.lock import read_lock
    from bfc.store.rundir import RunDir
    from bfc.train.config import TrainerSpec
    from bfc.train.rsl_rl import rsl_rl_config

    run = RunDir(Path(run_dir))
    info = run.read_info()
    algo = str(info.get("trainer", {}).get("algo", ""))
    if not algo.startswith("rsl_rl"):
        raise BfcError(
            f"export supports rsl-rl runs, this run was trained with {algo!r}",
            file=run.root,
            fix="train the Go1 spec with `trainer: {algo: rsl_rl.ppo}` (SB3 policies are not exported)",
        )
    resolved = read_lock(run.lock)
    cfg = copy.deepcopy(rsl_rl_config(TrainerSpec.model_validate(info["trainer"])))
    actor_class, actor_cfg = resolve_class(cfg["actor"])
    if actor_class is not MLPModel:
        raise BfcError(
            f"export supports rsl-rl's MLPModel actor, the run used {cfg['actor'].get('class_name')!r}",
            file=run.info,
            fix="train with the default actor (class_name: MLPModel)",
        )
    path = Path(checkpoint) if checkpoint is not None else run.rsl_rl_policy()
    try:
        state = torch.load(path, weights_only=True, map_location="cpu")
    except (OSError, RuntimeError, ValueError) as e:
        raise BfcError(f"cannot load the checkpoint ({e})", file=path, fix="re-train or pick another checkpoint") from e
    obs = TensorDict({"policy": torch.zeros(1, resolved.obs_dim)}, batch_size=[1])
    # The critic may read a privileged group (simulation ground truth); the exported actor must read only the
    # observation a robot can build.
    if cfg["obs_groups"].get("actor") != ["policy"]:
        raise BfcError(
            f"export expects the actor to read the 'policy' observation group alone, the run used "
            f"{cfg['obs_groups'].get('actor')}",
            file=run.info,
            field="trainer.hyperparameters.obs_groups.actor",
        )
    groups = {"actor": ["policy"]}
    num_actions = int(state["actor_state_dict"]["mlp." + _last_linear_key(state["actor_state_dict"])].shape[0])
    actor = actor_class(obs, groups, "actor", num_actions, **actor_cfg)
    actor.load_state_dict(state["actor_state_dict"], strict=True)
    actor.eval()
    return actor, info, path


def _last_linear_key(actor_state: dict[str, Any]) -> str:
    indices = sorted({int(k.split(".")[1]) for k in actor_state if k.startswith("mlp.") and k.endswith(".weight")})
    return f"{indices[-1]}.weight"


def _fold_normalizer(module: Any) -> bool:  # rsl-rl's exporter module
    """Fold ``module.obs_normalizer`` into ``module.mlp[0]``; return whether there was one to fold."""
    import torch
    from rsl_rl.modules import EmpiricalNormalization

    norm = module.obs_normalizer
    if not isinstance(norm, EmpiricalNormalization):
        return False
    first = module.mlp[0]
    if not isinstance(first, torch.nn.Linear):
        raise BfcError("cannot fold the observation normaliser: the MLP does not start with a linear layer")
    with torch.no_grad():
        mean = norm._mean.double().reshape(-1)
        denom = norm._std.double().reshape(-1) + float(norm.eps)
        weight = first.weight.double() / denom
        bias = first.bias.double() - weight @ mean
        first.weight.copy_(weight.to(first.weight.dtype))
        first.bias.copy_(bias.to(first.bias.dtype))
    module.obs_normalizer = torch.nn.Identity()
    return True


def _obs_groups(info: EnvInfo) -> tuple[ObsGroup, ...]:
    """The observation groups the env publishes (``EnvInfo.obs_groups``), as manifest groups.

    Raises:
        BfcError: The env publishes none, or one the deploy side cannot build from robot state.
    """
    published, env_id = info.obs_groups, info.env_id
    unknown = [g.name for g in published if g.name not in OBS_SOURCES]
    if not published or unknown:
        raise BfcError(
            f"{env_id} publishes the observation groups {[g.name for g in published]}; deploy builds "
            f"{list(OBS_SOURCES)} from robot state" + (f", not {unknown}" if unknown else ""),
            fix="update bfc/deploy/observation.py (and OBS_SOURCES) together with the env's observation",
        )
    return tuple(ObsGroup(source=g.name, start=g.start, size=g.size) for g in published)


def _go1_layout(resolved: ResolvedSpec) -> dict[str, Any]:
    """Observation, action, gains and rates read from the run's own env (one env, evaluation mode)."""
    from bfc.envs.go1.model import JOINT_NAMES, TORQUE_LIMITS
    from bfc.envs.registry import make_eval_batched_env

    # The layout is the same on every physics backend; the CPU one skips warp's kernel compile.
    extra = {"backend": "mujoco"} if resolved.env.backend is not None else {}
    env = make_eval_batched_env(resolved.env, num_envs=1, **extra)
    try:
        n = int(env.num_actions)
        default = [float(v) for v in env.default_joint_pos.cpu()]
        scales = [float(v) for v in env.obs_scales.cpu()]
        names = tuple(env.obs_names)
        groups = _obs_groups(env.bfc_env_info())
        offsets = [0.0] * len(names)  # the env observes joint positions relative to its default pose
        for g in groups:
            if g.source == "joint_pos":
                offsets[g.start : g.start + g.size] = default
        layout = {
            "task": env.task.name,
            "command_ranges": tuple((float(low), float(high)) for low, high in env.task.command_ranges),
            "joints": tuple(JOINT_NAMES),
            "obs": ObsLayout(names=names, scales=tuple(scales), offsets=tuple(offsets), groups=groups),
            "action": ActionLayout(
                scale=tuple(float(v) for v in env.action_scale.cpu()),
                default_pose=tuple(default),
                clip=float(env.clip_actions),
            ),
            "gains": PDGains(
                kp=(float(env.kp),) * n, kd=(float(env.kd),) * n, torque_limit=tuple(float(v) for v in TORQUE_LIMITS)
            ),
            "control": ControlSpec(
                rate_hz=1.0 / float(env.dt),
                dt=float(env.dt),
                train_physics_dt=float(env.physics.physics_dt),
                decimation=int(env.decimation),
            ),
        }
    finally:
        env.close()
    return layout


def export_run(
    run_dir: str | Path,
    out_dir: str | Path | None = None,
    formats: Sequence[str] = FORMATS,
    checkpoint: str | Path | None = None,
) -> Path:
    """Export a trained rsl-rl Go1 run as a deploy bundle.

    Args:
        run_dir: The run directory (``bfc train`` output with ``run.json``, ``lock.json``, ``final/model.pt``).
        out_dir: Bundle directory (default ``<run>/deploy/``); files in it are replaced.
        formats: Any of ``torchscript`` (``policy.pt``) and ``onnx`` (``policy.onnx``).
        checkpoint: Export this checkpoint instead of the final model.

    Returns:
        The bundle directory (holding ``manifest.json`` and the policy files).

    Raises:
        BfcError: Not a run, not an rsl-rl run, not a Go1 run, an unknown format, or a fold that changed the
            policy's outputs.
    """
    from bfc.compiler.lock import read_lock

    formats = tuple(dict.fromkeys(formats))
    unknown = [f for f in formats if f not in FORMATS]
    if unknown or not formats:
        raise BfcError(f"unknown export format(s) {unknown or list(formats)}", fix=f"choose from {list(FORMATS)}")
    run_dir = Path(run_dir)
    from bfc.store.rundir import RunDir

    run = RunDir(run_dir)
    info = run.read_info()
    env_id = str(info.get("env_id", ""))
    if not env_id.startswith("bfc/Go1-"):
        raise BfcError(
            f"deploy bundles are for the Go1 envs (bfc/Go1-*), this run trained {env_id!r}",
            file=run.root,
            fix="export a run of specs/go1/*.yaml",
        )
    actor, info, ckpt = load_actor(run_dir, checkpoint)
    resolved = read_lock(run.lock)
    barrier = BarrierManifest.from_resolved(resolved)
    barrier.compile()  # what deploy will do (its kernels resolve without importing code)
    layout = _go1_layout(resolved)
    out = Path(out_dir) if out_dir is not None else run.root / "deploy"

    jit_module = actor.as_jit()
    onnx_module = actor.as_onnx(verbose=False)
    folded = _fold_normalizer(jit_module)
    _fold_normalizer(onnx_module)
    jit_module.eval()
    onnx_module.eval()
    _check_fold(actor, jit_module, resolved.obs_dim)

    with warnings.catch_warnings():  # torch 2.13 deprecates both exporters it still ships
        warnings.simplefilter("ignore", DeprecationWarning)
        files = _write_policies(out, formats, jit_module, onnx_module, resolved.obs_dim)
    manifest = Manifest(
        bfc_version=__version__,
        created_at=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        spec_hash=resolved.content_hash(),
        env_id=env_id,
        task=layout["task"],
        robot="go1",
        source=RunSource(
            run_dir=str(run.root.resolve()),
            run_id=str(info.get("run_id", run.root.name)),
            checkpoint=str(ckpt.resolve().relative_to(run.root.resolve()))
            if ckpt.resolve().is_relative_to(run.root.resolve())
            else str(ckpt),
            timesteps=int(info.get("timesteps_done", info.get("timesteps", 0)) or 0),
            algo=str(info["trainer"]["algo"]),
            shaping=bool(info.get("shaping", True)),
            seed=int(info.get("seed", 0)),
        ),
        control=layout["control"],
        joints=layout["joints"],
        motor_order=SDK_MOTOR_ORDER,
        motor_index=tuple(SDK_MOTOR_ORDER.index(j) for j in layout["joints"]),
        obs=layout["obs"],
        action=layout["action"],
        gains=layout["gains"],
        barrier=barrier,
        normalizer_folded=folded,
        policy=files,
        command_ranges=layout["command_ranges"],
    )
    text = manifest.with_digest().to_json()
    durable_save(out / MANIFEST_NAME, lambda tmp: tmp.write_text(text, encoding="utf-8"), unique_tmp=True)
    return out


def _write_policies(
    out: Path,
    formats: tuple[str, ...],
    jit_module: Any,  # torch module
    onnx_module: Any,  # torch module
    obs_dim: int,
) -> dict[str, PolicyFile]:
    """Write ``policy.pt`` / ``policy.onnx`` atomically; return their manifest entries."""
    import torch

    files: dict[str, PolicyFile] = {}
    if "torchscript" in formats:
        path = out / _FILES["torchscript"]
        scripted = torch.jit.script(jit_module)
        durable_save(path, lambda tmp: scripted.save(str(tmp)), unique_tmp=True)
        files["torchscript"] = PolicyFile(file=path.name, sha256=sha256_file(path))
    if "onnx" in formats:
        path = out / _FILES["onnx"]

        def write_onnx(tmp: Path) -> None:
            torch.onnx.export(
                onnx_module,
                (torch.zeros(1, obs_dim),),
                str(tmp),
                export_params=True,
                opset_version=ONNX_OPSET,
                input_names=["obs"],
                output_names=["actions"],
                dynamic_axes={"obs": {0: "batch"}, "actions": {0: "batch"}},
                dynamo=False,
            )

        durable_save(path, write_onnx, unique_tmp=True)
        files["onnx"] = PolicyFile(file=path.name, sha256=sha256_file(path), opset=ONNX_OPSET)
    return files


def _check_fold(actor: Any, folded: Any, obs_dim: int) -> None:  # torch modules
    """The folded module must give the actor's mean action (checked on the normaliser's own statistics)."""
    import torch

    generator = torch.Generator().manual_seed(0)
    norm = actor.obs_normalizer
    if hasattr(norm, "_mean"):
        obs = norm._mean + norm._std * torch.randn(256, obs_dim, generator=generator)
    else:
        obs = torch.randn(256, obs_dim, generator=generator)
    from tensordict import TensorDict

    with torch.no_grad():
        expected = actor(TensorDict({"policy": obs}, batch_size=[obs.shape[0]]))
        got = folded(obs)
    scale = 1.0 + float(expected.abs().max())
    err = float((expected - got).abs().max())
    if not err <= _FOLD_TOLERANCE * scale:
        raise BfcError(f"folding the observation normaliser changed the policy's actions by {err:.3g}")
