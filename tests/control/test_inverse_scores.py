"""The controllers' inverse models scored beside the training-mean current and a linear least-squares fit."""

from __future__ import annotations

import numpy as np
import pytest
from omegaconf import OmegaConf

from smasense.control.inverse_scores import check, failed_fits, markdown, score_fitted, score_one
from smasense.nets.baselines import FailedFitError

B = OmegaConf.create({"judge_split": "val", "min_improvement": 0.2, "required": []})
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
              ("nn_inverse", (4, 5)): train_inverse_model(train["i_mA"], train["d_mm"], epochs=50),
              ("preisach", 20): identify_inverse(train["i_mA"], train["d_mm"], 20)}
    scores = score_fitted(fitted, train, val, B)
    assert set(scores) == {"pi_feedforward", "sliding_mode_nn", "preisach_mrac"}
    for s in scores.values():
        assert np.isfinite(s["val_rmse_mA"]) and set(s["baselines_rmse_mA"]) == {"constant", "linear"}
    assert scores["preisach_mrac"]["samples"] == 50  # scored at its identification step
