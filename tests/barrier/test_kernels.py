import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from bfc.barrier import check_kernel_params, exponential, get_kernel, kernel_names, quadratic, register_kernel
from bfc.errors import BfcError
from bfc.trust import allow_imports

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


@st.composite
def bounded_states(draw, max_d=6, max_n=5):
    d = draw(st.integers(1, max_d))
    n = draw(st.integers(1, max_n))
    lower = draw(arrays(np.float64, d, elements=st.floats(-5, 5)))
    width = draw(arrays(np.float64, d, elements=st.floats(0.05, 5)))
    s = draw(arrays(np.float64, (n, d), elements=finite))
    return s, lower, lower + width


def test_registry_has_builtins_and_rejects_unknown():
    assert {"quadratic", "exponential"} <= set(kernel_names())
    assert get_kernel("quadratic") is quadratic
    with pytest.raises(BfcError, match="registered kernels are"):
        get_kernel("cubic")
    with allow_imports():
        assert get_kernel("bfc.barrier.kernels:exponential") is exponential
        with pytest.raises(BfcError, match="cannot import"):
            get_kernel("bfc.nope:thing")


def test_a_kernel_named_by_a_file_is_not_imported_without_consent(monkeypatch):
    monkeypatch.delenv("BFC_ALLOW_IMPORTS", raising=False)
    with pytest.raises(BfcError, match="would run code") as err:
        get_kernel("os:system")
    assert "--allow-imports" in err.value.fix and "bfc.kernels" in err.value.fix
    with allow_imports(False), pytest.raises(BfcError, match="would run code"):
        get_kernel("bfc.barrier.kernels:exponential")


def test_register_kernel_refuses_a_second_function_under_the_same_name():
    @register_kernel("test_only_kernel")
    def first(s, lower, upper, *, a):
        return s, s

    with pytest.raises(ValueError, match="already registered"):

        @register_kernel("test_only_kernel")
        def second(s, lower, upper, *, a):
            return s, s


def test_check_kernel_params_against_signature():
    assert check_kernel_params(exponential, {"a": 1.0, "b": 2.0}) == []
    problems = check_kernel_params(exponential, {"a": 1.0, "c": 2.0})
    assert any("mandatory" in p and "'b'" in p for p in problems)
    assert any("does not accept" in p and "'c'" in p for p in problems)


def per_entry(kernel, s, lower, upper, **params):
    """h_l of each entry on its own, shape [N, D] (kernels return the sum over entries)."""
    columns = [kernel(s[:, j : j + 1], lower[j : j + 1], upper[j : j + 1], **params)[0] for j in range(s.shape[1])]
    return np.stack(columns, axis=1)


@settings(max_examples=100, deadline=None)
@given(bounded_states(), st.floats(0.01, 10), st.floats(1, 30))
def test_kernel_value_is_the_sum_of_per_entry_values(data, a, b):
    s, lower, upper = data
    for kernel, params in ((quadratic, {"a": a}), (exponential, {"a": a, "b": b})):
        h, grad = kernel(s, lower, upper, **params)
        assert h.shape == (s.shape[0],) and grad.shape == s.shape
        np.testing.assert_allclose(h, per_entry(kernel, s, lower, upper, **params).sum(1), rtol=1e-9, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(bounded_states(), st.floats(0.01, 10))
def test_quadratic_sign_inside_outside(data, a):
    s, lower, upper = data
    h = per_entry(quadratic, s, lower, upper, a=a)
    # Within 1e-150 of a bound, a * (s - max) * (min - s) underflows to 0 (hypothesis finds s = 5e-324 at a
    # bound of 0), so the strict sign holds from there on; the exponential twin below excludes 1e-6.
    inside = (s > lower + 1e-150) & (s < upper - 1e-150)
    outside = (s < lower - 1e-150) | (s > upper + 1e-150)
    assert np.all(h[inside] > 0)
    assert np.all(h[outside] < 0)


@settings(max_examples=200, deadline=None)
@given(bounded_states(), st.floats(0.01, 10), st.floats(1, 30))
def test_exponential_sign_inside_outside(data, a, b):
    s, lower, upper = data
    h = per_entry(exponential, s, lower, upper, a=a, b=b)
    outside = (s < lower - 1e-6) | (s > upper + 1e-6)  # closer than that, h rounds to 0
    assert np.all(h[outside] < 0)
    # Inside and far enough from both bounds that 2 exp(-b * distance) < 1: strictly positive.
    distance = np.minimum(s - lower, upper - s)
    deep = distance > np.log(2.0) / b + 1e-9
    assert np.all(h[deep] > 0)


@settings(max_examples=100, deadline=None)
@given(bounded_states(), st.floats(0.01, 5), st.floats(0.5, 10))
def test_gradients_match_finite_differences(data, a, b):
    s, lower, upper = data
    band = np.minimum(1.0, 5.0 * (upper - lower))
    s = np.clip(s, lower - band, upper + band)  # stay inside the quadratic's guard band (10 widths)
    eps = 1e-6
    for kernel, params in ((quadratic, {"a": a}), (exponential, {"a": a, "b": b})):
        _, grad = kernel(s, lower, upper, **params)
        numeric = (
            per_entry(kernel, s + eps, lower, upper, **params) - per_entry(kernel, s - eps, lower, upper, **params)
        ) / (2 * eps)
        np.testing.assert_allclose(grad, numeric, rtol=1e-4, atol=1e-4 * max(1.0, np.abs(grad).max()))


@settings(max_examples=100, deadline=None)
@given(bounded_states(), st.floats(0.01, 5), st.floats(0.5, 20))
def test_numpy_and_torch_give_the_same_numbers(data, a, b):
    s, lower, upper = data
    for kernel, params in ((quadratic, {"a": a}), (exponential, {"a": a, "b": b})):
        h_np, g_np = kernel(s, lower, upper, **params)
        h_t, g_t = kernel(torch.from_numpy(s), torch.from_numpy(lower), torch.from_numpy(upper), **params)
        np.testing.assert_allclose(h_t.numpy(), h_np, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(g_t.numpy(), g_np, rtol=1e-12, atol=1e-12)
        h32, _ = kernel(
            torch.from_numpy(s).float(), torch.from_numpy(lower).float(), torch.from_numpy(upper).float(), **params
        )
        np.testing.assert_allclose(h32.double().numpy(), h_np, rtol=1e-4, atol=1e-3)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_infinite_and_huge_states_give_finite_values(dtype):
    s = np.array([[np.inf, -np.inf, 1e30, -1e30, np.finfo(dtype).max]], dtype=dtype)
    lower = np.full(5, -1.0, dtype=dtype)
    upper = np.full(5, 1.0, dtype=dtype)
    for kernel, params in ((quadratic, {"a": 1.0}), (exponential, {"a": 1.0, "b": 50.0})):
        h, g = kernel(s, lower, upper, **params)
        assert np.all(np.isfinite(h)) and np.all(np.isfinite(g))
        assert np.all(h < 0)


def test_exponent_clip_is_where_the_barrier_stops_growing():
    lower, upper = np.array([-1.0]), np.array([1.0])
    far, farther = np.array([[1.0 + 30.0 / 10.0]]), np.array([[100.0]])
    h1, _ = exponential(far, lower, upper, a=1.0, b=10.0, max_exponent=30.0)
    h2, _ = exponential(farther, lower, upper, a=1.0, b=10.0, max_exponent=30.0)
    assert h1[0] == pytest.approx(h2[0])
    assert h1[0] == pytest.approx(1.0 - np.exp(30.0), rel=1e-9)
