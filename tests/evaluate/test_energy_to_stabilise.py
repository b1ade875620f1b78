"""CartPole's energy-to-stabilise protocol tells stabilised, recovered (still up, not within tolerance) and fell apart.

Three scripted controllers on ``bfc/CartPoleContinuous-v0`` with the env's own protocol tolerances: no force (the
upright start stays exactly upright; a 10° start falls), a bang-bang controller (keeps the pole up, but its
full-force switching keeps the rate above 0.1 rad/s) and a saturated PD controller (stabilises).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import bfc.envs  # noqa: F401  (registers bfc/CartPoleContinuous-v0)
from bfc.evaluate.evaluate import energy_to_stabilise
from bfc.metrics.episode import energy_meter_for


class _Metered(gym.Wrapper):
    """What ``energy_to_stabilise`` needs of ``EpisodeMetrics``: the env's energy meter as ``meter``."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.meter = energy_meter_for(env)


def _controller(gains: tuple[float, float, float, float] | None, bang: bool = False) -> Any:
    class Controller:
        def predict(self, obs: np.ndarray, deterministic: bool = True) -> tuple[np.ndarray, None]:
            u = 0.0 if gains is None else float(np.dot(gains, [obs[2], obs[3], obs[0], obs[1]]))
            u = (1.0 if u >= 0 else -1.0) if bang else u
            return np.clip(np.array([u], dtype=np.float32), -1.0, 1.0), None

    return Controller()


@pytest.fixture(scope="module")
def protocol() -> tuple[gym.Env, dict[str, Any]]:
    env = _Metered(gym.make("bfc/CartPoleContinuous-v0"))
    own = dict(env.unwrapped.bfc_stabilise_protocol)
    own["angles"] = (0.0, math.radians(10.0))
    return env, own


def test_no_force_stabilises_upright_and_falls_from_ten_degrees(protocol: tuple[gym.Env, dict[str, Any]]) -> None:
    env, own = protocol
    out = energy_to_stabilise(_controller(None), env, **own)
    assert out["stabilised"] == [True, False] and out["recovered"] == [True, False]
    assert out["steps"][1] < own["max_steps"]  # the fall ends the start early
    assert out["energy_abs_window"] == [0.0, 0.0]


def test_bang_bang_keeps_the_pole_up_without_stabilising(protocol: tuple[gym.Env, dict[str, Any]]) -> None:
    env, own = protocol
    out = energy_to_stabilise(_controller((3.0, 1.0, 0.05, 0.1), bang=True), env, **own)
    assert out["stabilised"] == [False, False] and out["recovered"] == [True, True]
    assert out["steps"] == [own["max_steps"]] * 2
    # Never stabilised: the energy to stabilise is the window's, and full force every step costs joules.
    assert out["energy_abs"] == pytest.approx(out["energy_abs_window"]) and min(out["energy_abs_window"]) > 5.0


def test_pd_stabilises_and_the_window_runs_on(protocol: tuple[gym.Env, dict[str, Any]]) -> None:
    env, own = protocol
    out = energy_to_stabilise(_controller((10.0, 2.0, 0.3, 0.6)), env, **own)
    assert out["stabilised"] == [True, True] and out["recovered"] == [True, True]
    assert out["steps"][1] < own["max_steps"]  # steps to the first calm step
    # The energy to stabilise stops at the first calm step; the window's goes on to the end.
    assert 0.0 < out["energy_abs"][1] <= out["energy_abs_window"][1]
