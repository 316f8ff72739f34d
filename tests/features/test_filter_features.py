"""Half-Gaussian filter (seed eqs. 4-5), R and P with the low-current policy, windows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smasense.features.electrical import resistance_power
from smasense.features.filter import half_gaussian_filter, half_gaussian_weights
from smasense.features.windows import WindowSpec, gather, valid_window_ends


def direct_eq4(u, n_window, sigma):
    """Equations (4)-(5) written out: y_t = sum_{i=n}^{0} w_i u_{t+i} / sum w_i, over existing samples."""
    y = np.empty(len(u))
    for t in range(len(u)):
        num = den = 0.0
        for i in range(0, -n_window, -1):
            if t + i < 0:
                break
            w = math.exp(-(i * i) / (2 * sigma * sigma)) / (sigma * math.sqrt(2 * math.pi))
            num += w * u[t + i]
            den += w
        y[t] = num / den
    return y


@pytest.mark.parametrize("n_window, sigma", [(1, 1.0), (8, 2.5), (64, 20.0)])
def test_filter_equals_direct_implementation(n_window, sigma):
    u = np.random.default_rng(0).normal(size=400).cumsum()
    np.testing.assert_allclose(half_gaussian_filter(u, n_window, sigma), direct_eq4(u, n_window, sigma),
                               rtol=1e-12, atol=1e-12)


def test_filter_is_causal():
    rng = np.random.default_rng(1)
    u = rng.normal(size=2000)
    base = half_gaussian_filter(u, 64, 20.0)
    for t in rng.integers(0, 1999, 20):
        changed = u.copy()
        changed[t + 1:] = rng.normal(size=len(u) - t - 1) * 100
        np.testing.assert_array_equal(half_gaussian_filter(changed, 64, 20.0)[:t + 1], base[:t + 1])


def test_filter_restarts_at_segments_and_confines_nan():
    u = np.ones(300)
    u[100:] = 5.0
    seg = np.r_[np.zeros(100), np.ones(200)].astype(int)
    y = half_gaussian_filter(u, 64, 20.0, seg)
    np.testing.assert_allclose(y[100:], 5.0)  # no memory of the previous segment
    u[150] = np.nan
    y = half_gaussian_filter(u, 64, 20.0, seg)
    assert np.all(np.isnan(y[150:214])) and np.all(np.isfinite(y[214:])) and np.all(np.isfinite(y[:150]))


def test_weights_are_the_half_gaussian():
    w = half_gaussian_weights(5, 2.0)
    assert w[0] == pytest.approx(1 / (2 * math.sqrt(2 * math.pi)))
    assert np.all(np.diff(w) < 0)
    with pytest.raises(ValueError):
        half_gaussian_weights(0, 1.0)


def test_resistance_and_power():
    v, i = np.array([5.0, 2.0]), np.array([50.0, 20.0])
    R, P, low = resistance_power(v, i, 2.0, "hold")
    np.testing.assert_allclose(R, [100.0, 100.0])
    np.testing.assert_allclose(P, [0.25, 0.04])
    assert not low.any()


def test_low_current_policies():
    v = np.array([1.0, 2.0, 0.0, 0.001, 3.0, 0.0, 0.0])
    i = np.array([0.0, 20.0, 0.0, 1.0, 30.0, np.nan, 0.5])
    R, P, low = resistance_power(v, i, 2.0, "hold")
    assert np.isnan(R[0])  # nothing to hold yet
    np.testing.assert_allclose(R[1:], [100, 100, 100, 100, 100, 100])
    assert list(low) == [True, False, True, True, False, True, True]
    assert np.all(np.isfinite(P[:5]))
    R, _, _ = resistance_power(v, i, 2.0, "mask")
    assert list(np.isfinite(R)) == [False, True, False, False, True, False, False]
    seg = np.array([0, 0, 0, 1, 1, 2, 2])  # holding never crosses a segment boundary
    R, _, _ = resistance_power(v, i, 2.0, "hold", seg)
    assert np.isnan(R[3]) and R[2] == 100 and np.isnan(R[5])
    with pytest.raises(ValueError, match="low-current policy"):
        resistance_power(v, i, 2.0, "divide")


def test_window_equals_samples_900_to_0_ms_back():
    spec = WindowSpec(10, 100)
    n = 5000
    x = np.stack([np.arange(n, dtype=float), -np.arange(n, dtype=float)], axis=1)
    ends = valid_window_ends(np.zeros(n, int), np.ones(n, bool), spec)
    assert ends[0] == 900 and ends[-1] == n - 1 and len(ends) == n - 900
    rng = np.random.default_rng(0)
    t = rng.choice(ends, 50)
    w = gather(x, t, spec)
    for k, tk in enumerate(t):
        np.testing.assert_array_equal(w[k, :, 0], [tk - 900, tk - 800, tk - 700, tk - 600, tk - 500,
                                                   tk - 400, tk - 300, tk - 200, tk - 100, tk])


def test_no_window_crosses_a_boundary_or_an_unusable_sample():
    spec = WindowSpec(10, 100)
    seg = np.r_[np.zeros(1500), np.ones(2000), 2 * np.ones(500)].astype(int)  # last segment too short
    usable = np.ones(4000, bool)
    usable[2500] = False
    ends = valid_window_ends(seg, usable, spec, warmup_samples=64)
    starts = ends - spec.span_samples
    assert np.all(seg[starts] == seg[ends])
    assert ends.min() == 900 + 64 and not np.any(ends >= 3500)
    covers = (ends[:, None] - spec.offsets[None, :]) == 2500
    assert not covers.any() and 2550 in ends  # 2550 - 100 k never lands on 2500
