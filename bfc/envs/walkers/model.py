"""A walker's model: Gymnasium's own XML (read from the installed package, never copied), compiled as it is.

An ``xml_file`` other than Gymnasium's default is accepted when it has the default file's layout (same joints,
bodies and actuators in the same order), so the observation and every index stay those of the Gymnasium id;
otherwise it is an error naming the kwarg.
"""

from __future__ import annotations

from pathlib import Path

import mujoco

from bfc.envs.mujoco_batched.model import load_spec
from bfc.envs.walkers.spec import WalkerSpec, gym_defaults
from bfc.errors import BfcSpecError

__all__ = ["layout_of", "load_walker_model"]


def layout_of(model: mujoco.MjModel) -> dict[str, tuple]:
    """What the observation layout depends on: joint names and types, bodies, actuators and their joints."""
    return {
        "joints": tuple((model.joint(j).name, int(model.jnt_type[j])) for j in range(model.njnt)),
        "bodies": tuple(model.body(b).name for b in range(model.nbody)),
        "actuators": tuple((model.actuator(a).name, int(model.actuator_trnid[a, 0])) for a in range(model.nu)),
        "sizes": (int(model.nq), int(model.nv), int(model.nu), int(model.nbody)),
    }


def _compile(path: Path) -> mujoco.MjModel:
    """Compile the MJCF file at ``path``, applying a ``settotalmass`` compiler attribute after compiling.

    MuJoCo 4 deprecates that attribute (Gymnasium's half_cheetah.xml sets 14 kg) in favour of mj_setTotalmass and
    mj_setConst on the compiled model. Done so, every numeric field of the model is bit-identical to what the
    deprecated attribute gives (tests/envs/test_walkers.py), so runs trained before the change stand.
    """
    spec = load_spec(path)
    total_mass = spec.compiler.settotalmass
    spec.compiler.settotalmass = -1.0  # MuJoCo's "unset"
    model = spec.compile()
    if total_mass > 0:
        mujoco.mj_setTotalmass(model, total_mass)
        mujoco.mj_setConst(model, mujoco.MjData(model))  # the constants that depend on the masses
    return model


def load_walker_model(spec: WalkerSpec, xml_file: Path) -> mujoco.MjModel:
    """Compile walker ``spec`` from ``xml_file`` (see the module docstring).

    Raises:
        BfcSpecError: ``xml_file`` does not compile, or its layout differs from Gymnasium's default file
            (field ``env.kwargs``, naming ``xml_file``).
    """
    try:
        model = _compile(xml_file)
    except ValueError as e:  # MuJoCo's compile and parse errors
        raise BfcSpecError(
            f"{spec.env_id}: xml_file {str(xml_file)!r} does not compile ({e})",
            field="env.kwargs",
            fix="fix the file, or drop xml_file to use Gymnasium's",
        ) from None
    from gymnasium.envs.mujoco.mujoco_env import expand_model_path

    default = Path(expand_model_path(gym_defaults(spec.name)["xml_file"]))
    if xml_file.resolve() != default.resolve():
        expected, got = layout_of(_compile(default)), layout_of(model)
        diff = [key for key in expected if expected[key] != got[key]]
        if diff:
            raise BfcSpecError(
                f"{spec.env_id}: xml_file {str(xml_file)!r} has another layout than Gymnasium's {default.name} "
                f"(its {', '.join(diff)} differ), so the observation would not be {spec.gym_id}'s; the batched "
                "env does not support the kwarg xml_file with a different layout",
                field="env.kwargs",
                fix=f"keep the joints, bodies and actuators of {default.name} (change masses, sizes, ... only), or "
                f"use gymnasium.make({spec.gym_id!r}, xml_file=...)",
            )
    return model
