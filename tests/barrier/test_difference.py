"""``hdot: difference``: ``(h(s_t) - h(s_{t-1})) / dt`` telescopes over a trajectory on every backend and kernel."""

import numpy as np
import pytest
import torch
from array_api_compat import array_namespace
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bfc.barrier import Barrier, BarrierTerm, kernel_names, register_kernel
from bfc.inject.single import SingleObservationBarrier

OBS_DIM = 10
DT = 0.05
WAVE = "test_difference_wave"


def wave(s, lower, upper, *, a, k=2.0):
    """A custom kernel that is neither quadratic nor exponential: ``a (s - lo)(hi - s) cos(k s)``."""
    xp = array_namespace(s)
    width = (s - lower) * (upper - s)
    h = xp.sum(a * width * xp.cos(k * s), axis=-1)
    dh_ds = a * ((lower + upper - 2.0 * s) * xp.cos(k * s) - k * width * xp.sin(k * s))
    return h, dh_ds


if WAVE not in kernel_names():
    register_kernel(WAVE)(wave)


def make_term(kernel, hdot="difference", **overrides):
    """One term per kernel, with gamma != 1 and weight != 1 (and scaled observations for the custom one)."""
    common = {"name": kernel, "hdot": hdot, "entry_names": ("p", "q")}
    if kernel == "exponential":
        fields = {
            "kernel_name": "exponential",
            "params": {"a": 0.2, "b": 6.0, "max_exponent": 30.0},
            "obs_indices": (0, 1),
            "velocity_indices": (6, 7),
            "lower": (-1.0, -0.5),
            "upper": (1.0, 0.8),
            "gamma": 0.7,
            "weight": 1.7,
        }
    elif kernel == "quadratic":
        fields = {
            "kernel_name": "quadratic",
            "params": {"a": 0.5, "max_excess": 10.0},
            "obs_indices": (2, 5),
            "velocity_indices": (8, 9),
            "lower": (-1.0, 0.0),
            "upper": (1.0, 2.0),
            "gamma": 2.0,
            "weight": 0.3,
        }
    else:
        fields = {
            "kernel_name": WAVE,
            "params": {"a": 0.8, "k": 1.5},
            "obs_indices": (3, 4),
            "velocity_indices": (7, 6),
            "lower": (-1.5, -1.0),
            "upper": (1.0, 2.0),
            "gamma": 1.3,
            "weight": 2.2,
            "obs_offset": (0.1, -0.2),
            "obs_scale": (2.0, 0.5),
            "velocity_scale": (0.5, 2.0),
        }
    if hdot != "analytic":
        fields["velocity_indices"] = None
    return BarrierTerm(**(common | fields | overrides))


BACKENDS = {
    "numpy64": (lambda x: np.asarray(x, dtype=np.float64), 1e-9),
    "torch64": (lambda x: torch.as_tensor(x, dtype=torch.float64), 1e-9),
    "torch32": (lambda x: torch.as_tensor(x, dtype=torch.float32), 1e-5),
}


def as64(x):
    if isinstance(x, torch.Tensor):
        return x.detach().double().cpu().numpy()
    return np.asarray(x, dtype=np.float64)


# Mostly near the bounds, sometimes far outside them (where the built-in kernels clip the state).
STATES = st.one_of(st.floats(-3, 3), st.sampled_from([-1e6, -40.0, 40.0, 1e6]))


@st.composite
def trajectories(draw):
    """States ``[T + 1, N, OBS_DIM]``, inside and outside every term's bounds."""
    steps = draw(st.integers(1, 12))
    n = draw(st.integers(1, 4))
    return draw(arrays(np.float64, (steps + 1, n, OBS_DIM), elements=STATES))


def check_parts(barrier, out, name, backend):
    """``terms == gamma_h + hdot``, each part weighted as documented, ``reward`` the sum of the terms."""
    term = next(t for t in barrier.terms if t.name == name)
    scale = barrier.dt if barrier.scale_by_dt else 1.0
    rtol = BACKENDS[backend][1] * 10
    h, rate = as64(out.h[name]), as64(out.rate[name])
    gamma_h, hdot, total = as64(out.gamma_h[name]), as64(out.hdot[name]), as64(out.terms[name])
    atol = rtol * (1.0 + np.max(np.abs(h)) + np.max(np.abs(rate)))
    np.testing.assert_allclose(total, gamma_h + hdot, rtol=rtol, atol=atol)
    np.testing.assert_allclose(gamma_h, term.gamma * term.weight * scale * h, rtol=rtol, atol=atol)
    np.testing.assert_allclose(hdot, term.weight * scale * rate, rtol=rtol, atol=atol)
    np.testing.assert_allclose(as64(out.reward), sum(as64(v) for v in out.terms.values()), rtol=rtol, atol=atol)


@pytest.mark.parametrize("backend", list(BACKENDS))
@pytest.mark.parametrize("kernel", ["exponential", "quadratic", "custom"])
@settings(max_examples=30, deadline=None)
@given(states=trajectories(), scale_by_dt=st.booleans())
def test_difference_telescopes_over_a_trajectory(kernel, backend, states, scale_by_dt):
    convert, tol = BACKENDS[backend]
    barrier = Barrier(terms=(make_term(kernel),), dt=DT, scale_by_dt=scale_by_dt)
    name = kernel
    assert barrier.needs_previous

    first = barrier(convert(states[0]))
    h0 = as64(first.h[name])
    # At an episode's start (no previous observation) the difference term pays no dh/dt at all.
    assert not np.any(as64(first.rate[name])) and not np.any(as64(first.hdot[name]))
    np.testing.assert_array_equal(as64(first.terms[name]), as64(first.gamma_h[name]))
    check_parts(barrier, first, name, backend)

    summed = np.zeros(states.shape[1])
    largest = np.abs(h0)
    h_t = h0
    for t in range(1, len(states)):
        out = barrier(convert(states[t]), convert(states[t - 1]))
        check_parts(barrier, out, name, backend)
        summed += as64(out.rate[name]) * DT
        h_t = as64(out.h[name])
        largest = np.maximum(largest, np.abs(h_t))
    np.testing.assert_allclose(summed, h_t - h0, rtol=tol, atol=tol * (1.0 + float(np.max(largest))) * len(states))


@pytest.mark.parametrize("backend", list(BACKENDS))
def test_the_rate_is_the_difference_of_h_over_dt_and_no_previous_gives_no_rate(backend):
    convert, tol = BACKENDS[backend]
    rng = np.random.default_rng(3)
    obs, prev = rng.uniform(-2, 2, (16, OBS_DIM)), rng.uniform(-2, 2, (16, OBS_DIM))
    terms = tuple(make_term(k) for k in ("exponential", "quadratic", "custom"))
    barrier = Barrier(terms=terms, dt=DT, scale_by_dt=True)
    out = barrier(convert(obs), convert(prev))
    before = barrier(convert(prev))
    for name in barrier.names:
        expected = (as64(out.h[name]) - as64(before.h[name])) / DT
        np.testing.assert_allclose(
            as64(out.rate[name]), expected, rtol=tol * 10, atol=tol * 10 * np.abs(expected).max()
        )
        check_parts(barrier, out, name, backend)
    alone = barrier(convert(obs), None)
    for name in barrier.names:
        assert not np.any(as64(alone.rate[name])) and not np.any(as64(alone.hdot[name]))
        np.testing.assert_array_equal(as64(alone.terms[name]), as64(alone.gamma_h[name]))
    np.testing.assert_allclose(as64(alone.reward), as64(alone.gamma_h_total), rtol=tol)
    assert not np.any(as64(alone.hdot_total))


def test_difference_does_not_need_velocity_entries():
    barrier = Barrier(terms=(make_term("quadratic"),), dt=DT)
    assert barrier.terms[0].velocity_indices is None
    obs = np.zeros((1, 6))  # only reads indices 2 and 5
    assert np.isfinite(barrier(obs, obs).reward).all()


# The single-observation fast path: the same reward, h and gamma * h as the batched barrier, in every mode.

PATH_TERMS = {
    "exponential": ("exponential", {}),
    "quadratic": ("quadratic", {}),
    "exponential_scaled": ("exponential", {"obs_scale": (2.0, 0.5), "obs_offset": (0.0, 0.3)}),
    "custom": ("custom", {}),
}
EXPECTED_PATH = {
    "exponential": "_exponential_fn",
    "quadratic": "_quadratic_fn",
    "exponential_scaled": "_general_fn",
    "custom": "_general_fn",
}


def fast_path_barrier(hdot, scale_by_dt):
    terms = []
    for name, (kernel, overrides) in PATH_TERMS.items():
        if hdot == "analytic" and "obs_scale" in overrides:
            overrides = overrides | {"velocity_scale": (0.5, 4.0)}
        terms.append(make_term(kernel, hdot=hdot, name=name, **overrides))
    return Barrier(terms=tuple(terms), dt=DT, scale_by_dt=scale_by_dt)


@pytest.mark.parametrize("hdot", ["analytic", "finite_difference", "difference"])
@settings(max_examples=60, deadline=None)
@given(
    obs=arrays(np.float64, OBS_DIM, elements=STATES),
    prev=arrays(np.float64, OBS_DIM, elements=STATES),
    scale_by_dt=st.booleans(),
    with_prev=st.booleans(),
)
def test_single_observation_fast_path_equals_the_batched_barrier(hdot, obs, prev, scale_by_dt, with_prev):
    barrier = fast_path_barrier(hdot, scale_by_dt)
    fast = SingleObservationBarrier(barrier)
    paths = [fn.__qualname__.split(".")[0] for fn in fast._fns]
    assert paths == [EXPECTED_PATH[name] for name in PATH_TERMS], "each kernel must take the path under test"
    prev = prev if with_prev else None
    total, per_term, hs = fast(obs, prev)
    out = barrier(obs[None], None if prev is None else prev[None])
    h_prev = barrier(prev[None]).h if prev is not None else None

    def close(value, expected, name):
        size = 1.0 + abs(float(out.h[name][0])) + (abs(float(h_prev[name][0])) if h_prev is not None else 0.0)
        assert value == pytest.approx(expected, rel=1e-12, abs=1e-12 * size / DT)

    for i, name in enumerate(barrier.names):
        close(per_term[i], float(out.terms[name][0]), name)
        close(hs[i], float(out.h[name][0]), name)
        close(fast.gamma_h[i], float(out.gamma_h[name][0]), name)
    assert len(fast.gamma_h) == len(barrier.names)
    total_size = sum(1.0 + abs(float(out.h[n][0])) for n in barrier.names)
    if h_prev is not None:
        total_size += sum(abs(float(h_prev[n][0])) for n in barrier.names)
    assert total == pytest.approx(float(out.reward[0]), rel=1e-12, abs=1e-12 * total_size / DT)
    if prev is None and hdot != "analytic":
        assert fast.gamma_h == pytest.approx(per_term, rel=1e-15, abs=0.0)  # no dh/dt at an episode's start
