"""The tracking-gap study (control/tracking_gap.py): its variants change exactly one thing, its split by target
direction is computed correctly; the full runs are checked end to end (tests/e2e: the reference variant equals the
closed loop's own seed-gain laser run)."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from smasense.config import compose_config
from smasense.control import stage, tracking_gap
from smasense.errors import ConfigError
from smasense.rig.params import rig_from_config, wire_from_config

RATE = 1000.0


def test_direction_split_puts_the_error_where_the_target_falls():
    t = np.r_[np.linspace(0, 1, 2000), np.ones(2000), np.linspace(1, 0, 2000)]
    true = t.copy()
    true[4100:] += 0.05  # wrong only while falling (its last 1900 ticks)
    d = tracking_gap.direction_rmse_mm(t, true, RATE)
    assert d["falling"]["share_of_squared_error"] == pytest.approx(1.0)
    assert d["falling"]["rmse_mm"] == pytest.approx(0.05 * np.sqrt(1900 / d["falling"]["ticks"]))
    assert d["rising"]["rmse_mm"] == 0.0 and d["holding"]["rmse_mm"] == 0.0
    assert sum(p["ticks"] for p in d.values()) == len(t)
    assert d["holding"]["ticks"] == pytest.approx(2000, abs=110)  # the slope window blurs the edges by 0.1 s


@pytest.fixture(scope="module")
def cfg():
    return compose_config("closedloop", ["tracking.enabled=false"])


def test_a_variant_changes_its_scenario_only(cfg):
    variants = cfg.closedloop.tracking_gap.variants
    view, job = tracking_gap.variant_job(cfg, "half_speed_target", variants.half_speed_target)
    base, slow = cfg.scenarios[job.scenario.split("@")[0]], view.scenarios[job.scenario]
    assert slow.time_stretch == 2.0 and "time_stretch" not in base
    assert (job.feedback, job.gains, job.controller) == ("laser", "seed", "pi_feedforward")
    assert tracking_gap.variant_job(cfg, "tuned_gains", variants.tuned_gains)[1].gains == "tuned"
    with pytest.raises(ConfigError, match="unknown keys"):
        tracking_gap.variant_job(cfg, "bad", OmegaConf.create({"gain": "tuned"}))


def test_time_stretch_plays_the_same_target_slower(cfg):
    scenario = cfg.scenarios.paper_multisine
    slow = OmegaConf.merge(OmegaConf.create(OmegaConf.to_container(scenario)), {"time_stretch": 2.0})
    fast_mm = stage.scenario_target(scenario, 3.0, RATE, seed=5, duration_scale=0.2)
    slow_mm = stage.scenario_target(slow, 3.0, RATE, seed=5, duration_scale=0.2)
    assert len(slow_mm) == 2 * len(fast_mm)
    np.testing.assert_allclose(slow_mm[::2], fast_mm, atol=1e-12)


def test_noise_factor_zero_switches_the_noise_off(cfg):
    rig0 = rig_from_config(cfg.rig)
    wire = wire_from_config(cfg.wires.type1, ambient_C=rig0.ambient_C)
    quiet = OmegaConf.create({"noise_factor": 0.0})
    _, _, r = stage.scenario_rig(wire, rig0, quiet, seed=1)
    assert rig0.laser_noise_rms_mm > 0 and rig0.adc_noise_rms_counts > 0
    assert (r.adc_noise_rms_counts, r.voltage_noise_rms_V, r.current_noise_rms_mA, r.laser_noise_rms_mm) == (0, 0, 0, 0)
