"""The quadratic CartPole bundle must reproduce the paper's closed form exactly."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import bfc
from bfc.compiler import compile_spec

from ..conftest import SPECS

PHI = 0.2095


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-2.4, 2.4),
    st.floats(-5, 5),
    st.floats(-0.5, 0.5),
    st.floats(-5, 5),
)
def test_quadratic_bundle_is_the_papers_closed_form(x, x_dot, theta, omega):
    compiled = compile_spec(SPECS / "cartpole/quadratic.yaml")
    a = compiled.resolved.barriers[0].params["a"]
    obs = np.array([[x, x_dot, theta, omega]])
    r_bf = float(compiled.barrier(obs).reward[0])
    expected = 1.0 + a * ((PHI**2 - theta**2) - 2.0 * theta * omega)
    assert 1.0 + r_bf == np.float64(expected) or abs(1.0 + r_bf - expected) < 1e-12


def test_closed_form_holds_through_the_env_wrapper():
    env = bfc.make_env(SPECS / "cartpole/quadratic.yaml")
    env.reset(seed=3)
    env.action_space.seed(3)
    for _ in range(30):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        theta, omega = float(obs[2]), float(obs[3])
        assert (
            reward == np.float64(1.0 + ((PHI**2 - theta**2) - 2.0 * theta * omega))
            or abs(reward - (1.0 + (PHI**2 - theta**2) - 2.0 * theta * omega)) < 1e-12
        )
        if terminated or truncated:
            break
