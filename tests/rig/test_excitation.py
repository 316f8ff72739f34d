"""Signal generators: ranges, frequencies, holds, determinism."""

from __future__ import annotations

import numpy as np
import pytest

from smasense.rig import excitation as ex

RATE = 1000.0


def test_random_amplitude_frequency_stays_in_range_and_varies():
    rng = np.random.default_rng(0)
    i = ex.random_amplitude_frequency(600, RATE, rng, low=5, high=90, frequency_min_Hz=0.02, frequency_max_Hz=0.2)
    assert i.shape == (600_000,)
    assert i.min() >= 5 - 1e-9 and i.max() <= 90 + 1e-9
    assert i.max() - i.min() > 60  # explores the range
    # each transition takes half a period: at least 1/(2*0.2) = 2.5 s between turning points
    d = np.diff(i)
    turns = np.flatnonzero(np.sign(d[1:]) != np.sign(d[:-1]))
    assert (np.diff(turns) / RATE).min() >= 2.5 - 1e-3
    assert 600 / 25 / 2 <= len(turns) <= 600 / 2.5
    assert np.max(np.abs(d)) < 90 * np.pi / 2 / 2500 + 1e-9  # smooth: bounded slope


def test_random_amplitude_frequency_is_deterministic():
    kw = dict(low=0, high=1, frequency_min_Hz=0.02, frequency_max_Hz=0.2)
    a = ex.random_amplitude_frequency(60, RATE, np.random.default_rng(4), **kw)
    b = ex.random_amplitude_frequency(60, RATE, np.random.default_rng(4), **kw)
    c = ex.random_amplitude_frequency(60, RATE, np.random.default_rng(5), **kw)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)


def test_sine_staircase_hold_step():
    s = ex.sine(60, RATE, mean=1.5, amplitude=1.0, frequency_Hz=1 / 15)
    assert s[0] == pytest.approx(0.5) and s.max() == pytest.approx(2.5, abs=1e-6)
    st = ex.staircase(10, RATE, levels=[0.5, 1.0, 2.0], step_s=2.0)
    assert list(st[[0, 2000, 4000, 6000]]) == [0.5, 1.0, 2.0, 0.5]
    assert np.all(ex.hold(3, RATE, level=1.25) == 1.25)
    s2 = ex.step(2, RATE, initial=0, final=2, at_s=0.5)
    assert s2[499] == 0 and s2[500] == 2


def test_multisine_with_holds_is_bounded_and_holds():
    y = ex.multisine_with_holds(300, RATE, np.random.default_rng(1), low=0.5, high=2.5)
    assert y.min() >= 0.5 - 1e-9 and y.max() <= 2.5 + 1e-9
    flat = np.abs(np.diff(y)) < 1e-12
    assert 0.1 < flat.mean() < 0.8  # there are holds, and there is motion
    assert np.max(np.abs(np.diff(y))) < 0.01  # continuous across hold boundaries


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="duration_s"):
        ex.hold(-1, RATE, level=0)
    with pytest.raises(ValueError, match="high > low"):
        ex.random_amplitude_frequency(1, RATE, np.random.default_rng(0), low=5, high=5,
                                      frequency_min_Hz=0.1, frequency_max_Hz=0.2)


@pytest.mark.parametrize("name", ["random_amplitude_frequency", "sine", "staircase", "hold", "step",
                                  "multisine_with_holds"])
def test_every_excitation_config_instantiates(name):
    from hydra.utils import instantiate

    from smasense.config import compose_config

    cfg = compose_config("simulate", [f"excitation={name}"])
    generator = instantiate(cfg.excitation)
    extra = {"low": 5, "high": 90, "frequency_min_Hz": 0.02, "frequency_max_Hz": 0.2} \
        if name == "random_amplitude_frequency" else {}
    y = generator(30.0, RATE, np.random.default_rng(0), **extra)
    assert y.shape == (30_000,) and np.all(np.isfinite(y))
