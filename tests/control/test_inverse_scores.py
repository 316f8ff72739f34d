"""The controllers' inverse models scored beside the training-mean current and a linear least-squares fit."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from smasense.control.inverse_scores import check, failed_fits, markdown, score_fitted, score_one, tracked_band_mm
from smasense.errors import ConfigError
from smasense.nets.baselines import FailedFitError

B = OmegaConf.create({"judge_split": "val", "min_improvement": 0.2, "required": [],
                      "inverse_band_fraction_of_stroke": [0.1, 0.85]})
CUBIC = np.array([60.0, 0.0, 0.0, 50.0])  # i(D) [mA], highest power first


def _signals(n: int, seed: int) -> dict[str, np.ndarray]:
    """A wire driven back and forth over 0-1.5 mm, its current a cubic of D plus noise and a hysteresis offset."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    d = 0.75 + 0.75 * np.sin(2 * np.pi * 0.5 * t + rng.uniform(0, 6)) ** 3
    i = np.polyval(CUBIC, d) + 2.0 * np.sign(np.gradient(d)) + rng.normal(0, 1.0, n)
    return {"d_mm": d, "i_mA": i}


def test_a_model_that_learned_the_law_passes_and_a_constant_one_fails():
    train, val = _signals(20_000, 0), _signals(5_000, 1)
    good = score_one("feedforward", CUBIC, train, val, "val", 0.2)
    assert good["verdict"]["passed"] and good["val_rmse_mA"] < 0.8 * good["baselines_rmse_mA"]["linear"]
    flat = score_one("feedforward", np.array([0.0, 0.0, 0.0, float(train["i_mA"].mean())]), train, val, "val", 0.2)
    assert not flat["verdict"]["passed"]
    assert flat["val_rmse_mA"] == pytest.approx(flat["baselines_rmse_mA"]["constant"], rel=1e-6)
    scores = {"type1": {"pi_feedforward": flat}}
    (msg_name, msg), = failed_fits(scores)
    assert msg_name == "pi_feedforward_inverse" and "on type1: val RMSE" in msg and "a failed fit" in msg
    assert "**FAILED FIT**" in markdown(scores, failed_fits(scores))
    check(scores, B, "closed_loop.md")  # not required: a warning only
    with pytest.raises(FailedFitError, match="pi_feedforward's cubic feedforward"):
        check(scores, OmegaConf.merge(B, {"required": ["pi_feedforward_inverse"]}), "closed_loop.md")


def test_every_offline_fitted_inverse_model_is_scored():
    """The stage's fitted models (feedforward, NN inverse, Preisach inverse) each get a row; the NN-direct
    controller fits nothing offline."""
    from smasense.control.controllers import fit_cubic_feedforward, train_inverse_model
    from smasense.control.preisach import identify_inverse

    train, val = _signals(20_000, 0), _signals(5_000, 1)
    fitted = {"feedforward": fit_cubic_feedforward(train["i_mA"], train["d_mm"]),
              ("nn_inverse", (4, 5)): train_inverse_model(train["i_mA"], train["d_mm"], max_steps=50),
              ("preisach", 20): identify_inverse(train["i_mA"], train["d_mm"], 20)}
    scores = score_fitted(fitted, train, val, B)
    assert set(scores) == {"pi_feedforward", "sliding_mode_nn", "preisach_mrac"}
    for s in scores.values():
        assert np.isfinite(s["val_rmse_mA"]) and set(s["baselines_rmse_mA"]) == {"constant", "linear"}
    lo, hi = scores["preisach_mrac"]["band_mm"]
    d_step = val["d_mm"][::100]  # scored at its identification step, inside the tracked band
    assert scores["preisach_mrac"]["samples"] == int(((d_step >= lo) & (d_step <= hi)).sum()) < 50


def _resting_wire(n: int, seed: int) -> dict[str, np.ndarray]:
    """A wire that rests at 0 mm up to 40 mA (any current below gives D = 0) and follows a hysteretic curve above."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    i = 45.0 + 40.0 * np.sin(2 * np.pi * 0.5 * t + rng.uniform(0, 6))
    shift = 4.0 * np.sign(np.gradient(i))  # the cooling branch lies at lower current
    d = 3.0 * np.clip((i - 40.0 - shift) / 45.0, 0.0, None) ** 0.5
    return {"d_mm": d + rng.normal(0, 1e-4, n), "i_mA": i}


class _Law:
    """A known law of (D, direction tag, velocity) as an inverse model (the NN inverse's interface)."""

    def __init__(self, law, deadband_mm: float = 0.03):
        self.law, self.deadband_mm = law, deadband_mm

    def features(self, d_mm):
        from smasense.control.inverse_features import motion_features
        return motion_features(d_mm, self.deadband_mm, 1e-3)

    def predict(self, d_mm):
        return self.law(self.features(d_mm))


# ``_resting_wire``'s current as a function of (D, direction tag): exact wherever the wire moves
_resting_wire_law = _Law(lambda x: 40.0 + 45.0 * (np.clip(x[:, 0], 0.0, None) / 3.0) ** 2 + 4.0 * x[:, 1])


def test_scored_in_the_tracked_band_only_where_the_controller_uses_the_model():
    """At rest (D ~ 0) the current is anything from 5 to 40 mA: no model of D can know it. A model exact in the
    tracked band passes; scored over all samples (the old scoring) the rest region hid that."""
    train, val = _resting_wire(20_000, 0), _resting_wire(5_000, 1)
    s = score_fitted({("nn_inverse", (4, 5)): _resting_wire_law}, train, val, B)["sliding_mode_nn"]
    assert s["verdict"]["passed"], s
    assert s["band_mm"][0] == pytest.approx(0.1 * np.percentile(train["d_mm"], 99.9))
    everywhere = score_one("nn_inverse", _resting_wire_law, train, val, "val", 0.2)
    assert not everywhere["verdict"]["passed"] and everywhere["val_rmse_mA"] > 3 * s["val_rmse_mA"]


def test_every_scenario_targets_inside_the_scored_band():
    """The band the inverse models are judged in covers every closed-loop scenario's target levels."""
    from pathlib import Path
    import yaml
    root = Path(__file__).resolve().parents[2]
    lo, hi = yaml.safe_load((root / "conf/pipeline.yaml").read_text())["baselines"]["inverse_band_fraction_of_stroke"]
    for f in sorted((root / "conf/scenario").glob("*.yaml")):
        levels = yaml.safe_load(f.read_text()).get("levels_fraction_of_stroke") or {}
        if {"mean", "amplitude"} <= set(levels):
            values = [levels["mean"] - levels["amplitude"], levels["mean"] + levels["amplitude"]]
        else:
            values = [x for v in levels.values() for x in (v if isinstance(v, list) else [v])]
        assert all(lo <= v + 1e-9 and v <= hi + 1e-9 for v in values), f"{f.name}: levels {values} outside [{lo}, {hi}]"


def _rate_dependent_wire(seconds: float, seed: int) -> dict[str, np.ndarray]:
    """A wire whose current depends on the direction and, saturating, on the rate of its motion (what the rig's
    latent heat and thermal lag do), driven by the seed's random-amplitude, random-frequency signal; it rests at
    0 mm, at any current, while the drive is below 0."""
    from smasense.control.inverse_features import motion_features
    from smasense.rig.excitation import random_amplitude_frequency

    rng = np.random.default_rng(seed)
    drive = random_amplitude_frequency(seconds, 1000.0, rng, low=-1.0, high=3.0, frequency_min_Hz=0.1,
                                       frequency_max_Hz=1.0)
    _, tag, v = motion_features(drive, 0.03, 1e-3).T
    i = 40.0 + 10.0 * drive + 4.0 * tag + 12.0 * np.tanh(v / 2.0) + rng.normal(0, 0.5, len(drive))
    return {"d_mm": np.clip(drive, 0.0, None) + rng.normal(0, 3e-4, len(drive)), "i_mA": i}


def test_the_nn_inverse_learns_the_rate_and_beats_its_linear_baseline():
    """The rig's current in the tracked band is nearly linear in D and its direction tag (scripts/
    diagnose_inverse_models.py: no f(D, tag) beats the linear fit by 20 %) but not in the rate: fitted on D, the
    dead-band tag and the velocity where the wire moves (D >= 0.1 mm), to convergence, the network beats the
    linear fit on the same inputs. (Without the velocity, or on the old 300 fixed steps, it does not; 500 steps
    keep the test in seconds, the rig data's fit runs to early stopping.)"""
    from smasense.control.controllers import train_inverse_model
    train, val = _rate_dependent_wire(80.0, 0), _rate_dependent_wire(20.0, 1)
    net = train_inverse_model(train["i_mA"], train["d_mm"], max_samples=10_000, max_steps=500)
    s = score_fitted({("nn_inverse", (4, 5)): net}, train, val, B)["sliding_mode_nn"]
    assert s["verdict"]["passed"], s


def test_a_model_that_cannot_be_scored_is_flagged_not_reported_and_stops_only_where_required():
    # a short log whose held-out part never enters the tracked band (the smoke profile's shape)
    train, val = _signals(20_000, 0), {"d_mm": np.zeros(2_000), "i_mA": np.full(2_000, 40.0)}
    s = score_one("feedforward", CUBIC, train, val, "val", 0.2, (0.1, 1.2))
    assert "unscored" in s and not s["verdict"]["passed"] and "val_rmse_mA" not in s
    scores = {"type1": {"pi_feedforward": s}}
    (name, msg), = failed_fits(scores)
    assert name == "pi_feedforward_inverse" and "too few to score it" in msg
    assert "**NOT SCORED**" in markdown(scores, failed_fits(scores))
    check(scores, B, "closed_loop.md")  # not required: a warning only
    with pytest.raises(FailedFitError, match="too few to score it"):
        check(scores, OmegaConf.merge(B, {"required": ["pi_feedforward_inverse"]}), "closed_loop.md")


def _straight_wire(n: int, seed: int) -> dict[str, np.ndarray]:
    """A wire whose current is a straight line of D (plus noise and a hysteresis offset): no cubic can beat it."""
    s = _signals(n, seed)
    i = 40.0 * s["d_mm"] + 30.0 + 2.0 * np.sign(np.gradient(s["d_mm"])) + np.random.default_rng(seed).normal(0, 1.0, n)
    return {"d_mm": s["d_mm"], "i_mA": i}


def test_auto_feedforward_is_the_cubic_where_it_beats_the_line_and_the_line_itself_where_not():
    from smasense.control.controllers import fit_cubic_feedforward
    from smasense.control.inverse_scores import choose_feedforward

    curved, curved_val = _signals(20_000, 0), _signals(5_000, 1)
    coef, kind = choose_feedforward("auto", curved, curved_val, B)
    assert kind == "cubic" and np.allclose(coef, fit_cubic_feedforward(curved["i_mA"], curved["d_mm"]))
    straight, straight_val = _straight_wire(20_000, 0), _straight_wire(5_000, 1)
    coef, kind = choose_feedforward("auto", straight, straight_val, B)
    assert kind == "linear" and len(coef) == 2
    band_mm = tracked_band_mm(straight, B.inverse_band_fraction_of_stroke)
    line = score_one("feedforward", coef, straight, straight_val, "val", 0.2, band_mm)
    # the line in use is the linear baseline itself: the same fit on the same band
    assert line["val_rmse_mA"] == pytest.approx(line["baselines_rmse_mA"]["linear"], rel=1e-9)
    assert choose_feedforward("cubic", straight, straight_val, B)[1] == "cubic"  # what was asked, judged later
    assert choose_feedforward("linear", curved, curved_val, B)[1] == "linear"
    with pytest.raises(ConfigError, match="unknown feedforward 'quintic'.*choices: auto, cubic, linear"):
        choose_feedforward("quintic", curved, curved_val, B)


def test_auto_feedforward_is_judged_on_the_held_out_split_not_on_what_it_was_fitted_on():
    """A cubic that fits its training data (a curved wire) but not the held-out data (whose current follows
    no law of D: only noise around the mean) is not used: the choice is the held-out verdict's."""
    from smasense.control.inverse_scores import choose_feedforward

    curved = _signals(20_000, 0)
    lawless = _signals(5_000, 1)
    lawless["i_mA"] = np.random.default_rng(1).normal(float(curved["i_mA"].mean()), 5.0, 5_000)
    assert choose_feedforward("auto", curved, curved, B)[1] == "cubic"  # on its own data it clearly wins
    assert choose_feedforward("auto", curved, lawless, B)[1] == "linear"


def test_the_line_in_use_is_shown_beside_the_cubic_it_replaced_and_is_no_failed_fit():
    from smasense.control.inverse_scores import choose_feedforward

    train, val = _straight_wire(20_000, 0), _straight_wire(5_000, 1)
    coef, kind = choose_feedforward("auto", train, val, B)
    required = OmegaConf.merge(B, {"required": ["pi_feedforward_inverse"]})
    scores = {"type1": score_fitted({"feedforward": coef}, train, val, B, kind)}
    s = scores["type1"]["pi_feedforward"]
    assert s["verdict"]["baseline_in_use"] == "linear" and s["verdict"]["passed"] is None
    assert not s["seed_cubic"]["verdict"]["passed"] and s["seed_cubic"]["val_rmse_mA"] > 0.8 * s["val_rmse_mA"]
    (name, msg), = failed_fits(scores)  # the cubic, not used, still warned as the failed fit it is
    assert name == "pi_feedforward_cubic_not_used" and "a failed fit, not used" in msg
    check(scores, required, "closed_loop.md")  # a warning only: what is in use, the baseline, did not fail
    assert "WARNING: failed fits" in markdown(scores, failed_fits(scores))
    assert "the baseline, in use (the seed's cubic:" in markdown(scores, [])
    assert "in use because the seed's cubic does not clearly beat it" in s["model"]
    # the line asked for where the cubic would have won says so, not that the cubic lost
    curved, curved_val = _signals(20_000, 0), _signals(5_000, 1)
    line, _ = choose_feedforward("linear", curved, curved_val, B)
    asked = score_fitted({"feedforward": line}, curved, curved_val, B, "linear")["pi_feedforward"]
    assert asked["seed_cubic"]["verdict"]["passed"] and "as configured (feedforward: linear)" in asked["model"]
    # the same line reported as a fitted model (the kind not passed on) fails its own baseline
    as_model = {"type1": score_fitted({"feedforward": coef}, train, val, B)}
    with pytest.raises(FailedFitError, match="pi_feedforward"):
        check(as_model, required, "closed_loop.md")
    # an explicit cubic on this wire is a failed fit where it is required
    cubic, _ = choose_feedforward("cubic", train, val, B)
    with pytest.raises(FailedFitError, match="pi_feedforward's cubic feedforward"):
        check({"type1": score_fitted({"feedforward": cubic}, train, val, B, "cubic")}, required, "closed_loop.md")
