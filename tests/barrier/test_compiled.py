import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bfc.barrier import Barrier, BarrierTerm
from bfc.errors import BarrierNaNError


def two_terms(hdot_second="finite_difference", scale_by_dt=False):
    quad = BarrierTerm(
        name="pos",
        kernel_name="quadratic",
        params={"a": 2.0},
        entry_names=("x", "y"),
        obs_indices=(0, 1),
        velocity_indices=(2, 3),
        lower=(-1.0, -2.0),
        upper=(1.0, 2.0),
        gamma=0.5,
        weight=2.0,
    )
    exp = BarrierTerm(
        name="angle",
        kernel_name="exponential",
        params={"a": 0.1, "b": 10.0},
        entry_names=("theta", "phi"),
        obs_indices=(4, 6),
        lower=(-0.5, -0.5),
        upper=(0.5, 0.5),
        hdot=hdot_second,
        velocity_indices=(5, 7) if hdot_second == "analytic" else None,
    )
    return Barrier(terms=(quad, exp), dt=0.1, scale_by_dt=scale_by_dt)


def reference(obs, prev, barrier):
    """Straight-line NumPy evaluation of the paper's formulas, for comparison."""
    total = np.zeros(len(obs))
    for t in barrier.terms:
        s = obs[:, list(t.obs_indices)]
        lo, hi = np.array(t.lower), np.array(t.upper)
        if t.kernel_name == "quadratic":
            a = t.params["a"]
            h = (a * (s - hi) * (lo - s)).sum(-1)
            grad = a * (lo + hi - 2 * s)
        else:
            a, b = t.params["a"], t.params["b"]
            h = (a * (1 - (np.exp(b * (s - hi)) + np.exp(b * (lo - s))))).sum(-1)
            grad = a * b * (np.exp(b * (lo - s)) - np.exp(b * (s - hi)))
        if t.hdot == "analytic":
            rate = obs[:, list(t.velocity_indices)]
        elif prev is not None:
            rate = (s - prev[:, list(t.obs_indices)]) / barrier.dt
        else:
            rate = np.zeros_like(s)
        r = (grad * rate).sum(-1) + t.gamma * h
        total += t.weight * r * (barrier.dt if barrier.scale_by_dt else 1.0)
    return total


@settings(max_examples=50, deadline=None)
@given(
    arrays(np.float64, (4, 8), elements=st.floats(-2, 2)),
    arrays(np.float64, (4, 8), elements=st.floats(-2, 2)),
    st.booleans(),
)
def test_matches_reference_formulas_and_terms_sum_to_total(obs, prev, scale_by_dt):
    barrier = two_terms(scale_by_dt=scale_by_dt)
    out = barrier(obs, prev)
    np.testing.assert_allclose(out.reward, reference(obs, prev, barrier), rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(sum(out.terms.values()), out.reward, rtol=1e-12, atol=1e-12)
    assert set(out.terms) == set(out.h) == {"pos", "angle"}
    assert out.reward.shape == (4,)


def test_torch_and_numpy_agree_and_stay_on_torch():
    rng = np.random.default_rng(0)
    obs, prev = rng.normal(size=(64, 8)), rng.normal(size=(64, 8))
    barrier = two_terms()
    out_np = barrier(obs, prev)
    out_t = barrier(torch.from_numpy(obs), torch.from_numpy(prev))
    assert isinstance(out_t.reward, torch.Tensor)
    np.testing.assert_allclose(out_t.reward.numpy(), out_np.reward, rtol=1e-12)
    out_32 = barrier(torch.from_numpy(obs).float(), torch.from_numpy(prev).float())
    assert out_32.reward.dtype == torch.float32
    np.testing.assert_allclose(out_32.reward.double().numpy(), out_np.reward, rtol=1e-4, atol=1e-4)


@settings(max_examples=50, deadline=None)
@given(arrays(np.float64, (5, 8), elements=st.floats(-3, 3)))
def test_entry_excess_is_each_entrys_distance_outside_and_excess_its_largest(obs):
    barrier = two_terms()
    columns = [0, 1, 4, 6]  # x, y (pos), theta, phi (angle)
    lower, upper = np.array([-1.0, -2.0, -0.5, -0.5]), np.array([1.0, 2.0, 0.5, 0.5])
    expected = np.maximum(0.0, np.maximum(obs[:, columns] - upper, lower - obs[:, columns]))
    np.testing.assert_array_equal(barrier.entry_excess(obs), expected)
    np.testing.assert_array_equal(barrier.excess(obs), expected.max(axis=1))
    on_torch = barrier.entry_excess(torch.from_numpy(obs))
    assert isinstance(on_torch, torch.Tensor) and on_torch.shape == (5, 4)
    np.testing.assert_array_equal(on_torch.numpy(), expected)
    assert barrier.entry_names == ("pos/x", "pos/y", "angle/theta", "angle/phi")


def test_finite_difference_without_previous_contributes_only_gamma_h():
    barrier = two_terms()
    obs = np.zeros((2, 8))
    out = barrier(obs, None)
    assert out.terms["angle"] == pytest.approx(out.h["angle"])


def test_nan_is_an_error_naming_the_entry():
    barrier = two_terms(hdot_second="analytic")
    obs = np.zeros((3, 8))
    obs[1, 6] = np.nan
    with pytest.raises(BarrierNaNError, match=r"entry 'phi' \(observation index 6\) of env 1.*barrier 'angle'"):
        barrier(obs)
    obs = np.zeros((3, 8))
    obs[2, 3] = np.nan
    with pytest.raises(BarrierNaNError, match=r"rate of entry 'y'"):
        barrier(torch.from_numpy(obs))


def test_nan_outside_the_constrained_entries_is_not_an_error():
    barrier = two_terms(hdot_second="analytic")
    obs = np.zeros((1, 9))
    obs[0, 8] = np.nan
    assert np.isfinite(barrier(obs).reward).all()


@pytest.mark.parametrize("value", [np.inf, -np.inf, 1e300, -1e300])
def test_infinite_states_and_rates_give_finite_rewards(value):
    for hdot in ("analytic", "finite_difference"):
        barrier = two_terms(hdot_second=hdot)
        obs = np.full((2, 8), value)
        prev = np.full((2, 8), -value)
        out = barrier(obs, prev)
        assert np.isfinite(out.reward).all()
        big = float(np.clip(value, -3e38, 3e38))
        out32 = barrier(torch.full((2, 8), big, dtype=torch.float32), torch.full((2, 8), -big, dtype=torch.float32))
        assert torch.isfinite(out32.reward).all()


def test_scaled_observations_are_unscaled_before_the_kernel():
    plain = BarrierTerm(
        name="q",
        kernel_name="exponential",
        params={"a": 1.0, "b": 5.0},
        entry_names=("q",),
        obs_indices=(0,),
        velocity_indices=(1,),
        lower=(-1.0,),
        upper=(1.5,),
    )
    # The env observes 2 * (q - 0.3) and 0.05 * qd.
    scaled = BarrierTerm(
        name="q",
        kernel_name="exponential",
        params={"a": 1.0, "b": 5.0},
        entry_names=("q",),
        obs_indices=(0,),
        velocity_indices=(1,),
        lower=(-1.0,),
        upper=(1.5,),
        obs_offset=(0.3,),
        obs_scale=(2.0,),
        velocity_scale=(0.05,),
    )
    q, qd = np.array([[-0.8], [1.2], [2.0]]), np.array([[1.0], [-3.0], [0.5]])
    physical = Barrier(terms=(plain,), dt=0.02)(np.hstack([q, qd]))
    observed = Barrier(terms=(scaled,), dt=0.02)(np.hstack([2.0 * (q - 0.3), 0.05 * qd]))
    np.testing.assert_allclose(observed.reward, physical.reward, rtol=1e-12)


def test_range_fraction_places_physical_states_in_the_bound_range():
    scaled = BarrierTerm(name="q", kernel_name="quadratic", params={"a": 1.0}, entry_names=("q0", "q1"),
                         obs_indices=(0, 2), lower=(-1.0, 0.0), upper=(1.0, 2.0), obs_offset=(0.3, 0.0),
                         obs_scale=(2.0, 1.0), hdot="difference")  # fmt: skip
    q = np.array([[-1.0, 2.0], [0.0, 1.0], [2.0, -1.0]])  # lower / upper, middles, outside on both sides
    obs = np.stack([2.0 * (q[:, 0] - 0.3), np.zeros(3), q[:, 1]], axis=1)  # the env observes 2 (q0 - 0.3)
    fraction = Barrier(terms=(scaled,), dt=0.02).range_fraction(obs)["q"]
    np.testing.assert_allclose(fraction, [[0.0, 1.0], [0.5, 0.5], [1.5, -0.5]], atol=1e-12)
    as_torch = Barrier(terms=(scaled,), dt=0.02).range_fraction(torch.from_numpy(obs))["q"]
    assert isinstance(as_torch, torch.Tensor) and torch.allclose(as_torch, torch.from_numpy(fraction))


def test_term_validation():
    with pytest.raises(ValueError, match="analytic hdot needs velocity_indices"):
        BarrierTerm(
            name="x",
            kernel_name="quadratic",
            params={"a": 1},
            entry_names=("x",),
            obs_indices=(0,),
            lower=(0.0,),
            upper=(1.0,),
        )
    with pytest.raises(ValueError, match="lower has 2 entries"):
        BarrierTerm(
            name="x",
            kernel_name="quadratic",
            params={"a": 1},
            entry_names=("x",),
            obs_indices=(0,),
            lower=(0.0, 1.0),
            upper=(1.0,),
            hdot="none",
        )
    with pytest.raises(ValueError, match="dt must be"):
        Barrier(terms=two_terms().terms, dt=0.0)
