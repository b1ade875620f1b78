"""Compiling an MJCF the way the batched envs simulate it: edits made through ``mujoco.MjSpec``, files untouched.

Edits shared by the envs (each env picks the ones it needs; the walkers need none):

- :func:`strip_visual_assets`: textures and materials dropped. They only matter to a renderer, and a model per
  env (the rollout backend) would copy them ``N`` times (the Go1's skybox alone is 4.7 MB).
"""

from __future__ import annotations

from pathlib import Path

import mujoco

__all__ = ["load_spec", "strip_visual_assets"]


def load_spec(path: str | Path) -> mujoco.MjSpec:
    """Parse an MJCF file (includes and assets relative to it) without compiling it."""
    return mujoco.MjSpec.from_file(str(path))


def strip_visual_assets(spec: mujoco.MjSpec) -> None:
    """Drop every texture and material (and the geoms' references to them)."""
    for geom in spec.geoms:
        geom.material = ""
    for texture in list(spec.textures):
        spec.delete(texture)
    for material in list(spec.materials):
        spec.delete(material)
