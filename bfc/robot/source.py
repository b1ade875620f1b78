"""One entry point for every robot source: a URDF file, an MJCF file or a Gymnasium env id."""

from __future__ import annotations

import contextlib
from pathlib import Path

from bfc.errors import BfcError
from bfc.robot.joints import RobotDescription
from bfc.robot.table import TABLE_SUFFIXES, load_limits_table
from bfc.robot.xml import iter_start_tags

__all__ = ["MJCF_SUFFIXES", "URDF_SUFFIXES", "load_robot", "resolve_robot_path"]

URDF_SUFFIXES = frozenset({".urdf"})
MJCF_SUFFIXES = frozenset({".xml", ".mjcf"})


def resolve_robot_path(source: str | Path, base_dir: Path | None = None) -> Path:
    """The path of a robot file: absolute paths as they are, relative ones under ``base_dir`` when given.

    Args:
        source: The path as written (``~`` is expanded).
        base_dir: The folder relative paths are relative to (usually the spec file's folder).

    Returns:
        The resolved path (not checked for existence).
    """
    path = Path(source)
    with contextlib.suppress(RuntimeError):  # "~nosuchuser/...": keep it as written, so the user gets "not found"
        path = path.expanduser()
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    return path


def _root_tag(path: Path) -> str | None:
    """The root element's tag, read lazily; ``None`` if the file is not well-formed XML."""
    return iter_start_tags(path)


def load_robot(source: str, base_dir: Path | None = None, keyframe: str | None = None) -> RobotDescription:
    """Load joint limits from a ``.urdf`` file, an ``.xml``/``.mjcf`` file, a limits table or a Gymnasium env id.

    Anything without a URDF or MJCF suffix is treated as a Gymnasium env id (``"HalfCheetah-v5"``). An ``.xml``
    file whose root element is ``<robot>`` is read as URDF.

    Args:
        source: File path (relative to ``base_dir`` when not absolute) or env id.
        base_dir: Folder that relative file paths are relative to; ``None`` means the working directory.
        keyframe: MJCF keyframe to take the nominal pose from (MJCF only).

    Returns:
        The robot description.

    Raises:
        BfcError: If the file is missing or unreadable, the env id is unknown, or a keyframe is given for a
            source that has none.
    """
    suffix = Path(source).suffix.lower()
    if suffix in TABLE_SUFFIXES:
        path = resolve_robot_path(source, base_dir)
        if not path.is_file():
            raise BfcError(f"limits table '{source}' not found", file=path, fix="check the path")
        return load_limits_table(path)
    if suffix in URDF_SUFFIXES | MJCF_SUFFIXES:
        path = resolve_robot_path(source, base_dir)
        if not path.is_file():
            where = f" (resolved against {base_dir})" if base_dir is not None and not Path(source).is_absolute() else ""
            raise BfcError(
                f"robot file '{source}' not found{where}",
                file=path,
                fix="check the path; relative paths are relative to the spec file's folder",
            )
        # MuJoCo compiles a URDF saved as .xml itself, without its velocity limits: read it as URDF instead.
        if suffix in URDF_SUFFIXES or (suffix == ".xml" and _root_tag(path) == "robot"):
            if keyframe is not None:
                raise BfcError(
                    f"keyframe '{keyframe}' given for a URDF, which has no keyframes",
                    file=path,
                    fix="drop the keyframe (URDF nominal pose is the zero pose) or use an MJCF file",
                )
            from bfc.robot.urdf import load_urdf

            return load_urdf(path)
        from bfc.robot.mjcf import load_mjcf

        return load_mjcf(path, keyframe=keyframe)

    maybe_file = resolve_robot_path(source, base_dir)
    if suffix and maybe_file.is_file():
        raise BfcError(
            f"unsupported robot description format '{suffix}'",
            file=maybe_file,
            fix="give a .urdf, .xml or .mjcf file, or a Gymnasium env id",
        )
    if keyframe is not None:
        raise BfcError(
            f"keyframe '{keyframe}' given for Gymnasium env '{source}'; the nominal pose of an env is its init_qpos",
            fix="drop the keyframe, or point at the env's MJCF file instead",
        )
    from bfc.robot.gym_env import load_gym_env_model

    return load_gym_env_model(source)
