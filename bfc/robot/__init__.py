"""Joint limits, nominal poses and observation indices from robot descriptions.

Sources are URDF files (yourdfpy, meshes never loaded), MJCF files (MuJoCo) and Gymnasium MuJoCo envs.
Importing this package is cheap: mujoco, yourdfpy, gymnasium and rich are imported inside the functions
that need them.

Example:
    >>> from bfc.robot import load_robot
    >>> desc = load_robot("HalfCheetah-v5")  # doctest: +SKIP
    >>> [j.obs_index for j in desc.select("b*")]  # doctest: +SKIP
    [2, 3, 4]
"""

from __future__ import annotations

from bfc.robot.compare import JointDiff, compare_descriptions
from bfc.robot.gym_env import describe_env, load_gym_env_model
from bfc.robot.joints import JointLimits, RobotDescription
from bfc.robot.mjcf import load_mjcf
from bfc.robot.render import descriptions_to_json, render_bounds_table, render_comparison_table
from bfc.robot.source import load_robot
from bfc.robot.urdf import load_urdf

__all__ = [
    "JointDiff",
    "JointLimits",
    "RobotDescription",
    "compare_descriptions",
    "describe_env",
    "descriptions_to_json",
    "load_gym_env_model",
    "load_mjcf",
    "load_robot",
    "load_urdf",
    "render_bounds_table",
    "render_comparison_table",
]
