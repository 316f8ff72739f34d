"""The rig model: one kernel for stepping and whole runs, determinism, source limits, sensor chain."""

from __future__ import annotations

import numpy as np
import pytest

from smasense.logs.calibration import card_to_physical
from smasense.rig import physics as ph
from smasense.rig.excitation import random_amplitude_frequency
from smasense.rig.model import NoiseStream, SimulatedRig


def _current(wire, seconds, rate, seed=3):
    return random_amplitude_frequency(seconds, rate, np.random.default_rng(seed), low=wire.char_current_min_mA,
                                      high=wire.char_current_max_mA, frequency_min_Hz=0.1, frequency_max_Hz=0.2)


@pytest.mark.parametrize("name", ["type1", "type2", "type3"])
def test_stepping_equals_whole_run(wires, rig_params, name):
    wire = wires[name]
    ramp = np.linspace(0.0, wire.current_max_mA, 5000)
    current = np.concatenate([ramp, np.full(2000, wire.current_max_mA), ramp[::-1]])  # through the transformation
    whole = SimulatedRig(wire, rig_params, seed=11).run(current)
    stepper = SimulatedRig(wire, rig_params, seed=11)
    rows = np.array([stepper.step(c).copy() for c in current])
    for k, field in enumerate(ph.OUTPUT_NAMES):
        np.testing.assert_array_equal(rows[:, k], getattr(whole, field), err_msg=field)
    assert whole.d_true_mm.max() > 0.5  # the run transformed, so the comparison covers the kinetics


def test_runs_in_chunks_equal_one_run(wires, rig_params):
    current = _current(wires["type1"], 10.0, rig_params.sample_rate_Hz)
    whole = SimulatedRig(wires["type1"], rig_params, seed=5).run(current)
    chunked = SimulatedRig(wires["type1"], rig_params, seed=5)
    parts = [chunked.run(current[a:b]) for a, b in ((0, 1), (1, 5000), (5000, 5001), (5001, len(current)))]
    np.testing.assert_array_equal(np.concatenate([p.laser_adc for p in parts]), whole.laser_adc)
    np.testing.assert_array_equal(np.concatenate([p.T_C for p in parts]), whole.T_C)


def test_noise_stream_is_chunk_invariant():
    a = NoiseStream(7, block=16)
    b = NoiseStream(7, block=1000)
    got = np.concatenate([a.take(n) for n in (1, 3, 30, 2, 64)])
    np.testing.assert_array_equal(got, b.take(100))


def test_same_seed_same_trace_other_seed_other_noise(wires, rig_params):
    current = _current(wires["type1"], 5.0, rig_params.sample_rate_Hz)
    a = SimulatedRig(wires["type1"], rig_params, seed=1).run(current)
    b = SimulatedRig(wires["type1"], rig_params, seed=1).run(current)
    c = SimulatedRig(wires["type1"], rig_params, seed=2).run(current)
    np.testing.assert_array_equal(a.v_adc, b.v_adc)
    assert not np.array_equal(a.v_adc, c.v_adc)


def test_current_source_limits(wires, rig_params):
    wire = wires["type1"]
    rig = SimulatedRig(wire, rig_params, seed=0)
    trace = rig.run(np.array([-20.0, np.nan, 1e4, 30.0]))
    noise = 6 * rig_params.source_noise_rms_mA
    assert trace.i_true_mA[0] <= noise and trace.i_true_mA[1] <= noise  # negative and NaN: off
    assert trace.i_true_mA[2] <= wire.current_max_mA + noise  # clipped to the wire's range
    assert abs(trace.i_true_mA[3] - 30.0) < 0.1
    assert np.all(trace.i_true_mA >= 0)


def test_compliance_voltage_limits_current(wires, rig_params):
    import dataclasses

    low_compliance = dataclasses.replace(rig_params, source_compliance_V=2.0)
    trace = SimulatedRig(wires["type1"], low_compliance, seed=0).run(np.full(10, 80.0))
    assert np.all(trace.v_true_V <= 2.0 + 0.01)


def test_adc_chain_round_trips_through_the_run_card_calibration(wires, rig_params):
    from smasense.rig.simulate import RunSpec, run_card

    wire = wires["type1"]
    trace = SimulatedRig(wire, rig_params, seed=0).run(_current(wire, 20.0, rig_params.sample_rate_Hz))
    card = run_card(wire, rig_params, RunSpec("type1", "train", 20.0), {"_target_": "x.y"}, 0)
    v = card_to_physical(card, "v", trace.v_adc)
    i = card_to_physical(card, "i", trace.i_adc)
    d = card_to_physical(card, "laser", trace.laser_adc)
    assert np.sqrt(np.mean((v - trace.v_true_V) ** 2)) < 2e-3  # V
    assert np.sqrt(np.mean((i - trace.i_true_mA) ** 2)) < 0.02  # mA
    assert np.sqrt(np.mean((d - trace.d_true_mm) ** 2)) < 3e-3  # mm: laser noise + 3 um resolution
    assert np.all((trace.v_adc >= 0) & (trace.v_adc <= rig_params.adc_full_scale_counts))


def test_laser_out_of_range_saturates_the_adc(wires, rig_params):
    import dataclasses

    # laser zeroed near the top of its range: the contracted slider leaves it
    shifted = dataclasses.replace(rig_params, laser_zero_reading_mm=9.0)
    trace = SimulatedRig(wires["type1"], shifted, seed=0).run(np.full(20000, wires["type1"].current_max_mA))
    full_scale_pin = shifted.laser_range_mm / shifted.laser_gain_mm_per_V
    expected = round(full_scale_pin / shifted.adc_reference_V * shifted.adc_full_scale_counts)
    assert trace.d_true_mm[-1] > 2.5
    assert np.all(np.abs(trace.laser_adc[-100:] - expected) <= 8)
