"""Closed loop: metrics by hand, controllers against open loop, determinism, safety and the monitor."""

from __future__ import annotations

import copy
import json

import numpy as np
import pytest
from omegaconf import OmegaConf

from smasense.control.controllers import NNDirectOnline, PIFeedforward, SlidingModeNNInverse, fit_cubic_feedforward, \
    train_inverse_model
from smasense.control.preisach import Preisach, PreisachMRAC, identify_inverse
from smasense.control.metrics import static_error_after_holds, step_metrics, tracking_metrics
from smasense.control.monitor import PlausibilityMonitor, calibrate, detector_counts, detector_rates, detector_summary
from smasense.control.runner import run_closed_loop
from smasense.nets.baselines import FailedFitError
from smasense.rig.excitation import multisine_with_holds
from smasense.rig.model import SimulatedRig
from smasense.rig.simulate import RunSpec, run_card

RATE = 1000.0


def test_tracking_metrics_by_hand():
    m = tracking_metrics(np.zeros(4), np.array([0.1, -0.1, 0.2, 0.0]))
    assert m["rmse_mm"] == pytest.approx(np.sqrt(0.06 / 4))
    assert m["mae_mm"] == pytest.approx(0.1)
    assert m["pe95_mm"] == pytest.approx(np.percentile([0.1, 0.1, 0.2, 0.0], 95))
    assert m["max_abs_mm"] == pytest.approx(0.2)


def test_step_and_hold_metrics_by_hand():
    t = np.r_[np.zeros(1000), np.ones(4000)]
    y = t.copy()
    y[1000:1500] = np.linspace(0, 1.1, 500)  # overshoots 10 %, then settles at 1.5 s... 
    y[1500:2000] = 1.1 - np.linspace(0, 0.1, 500)
    m = step_metrics(t, y, RATE)
    assert m["overshoot_pct"] == pytest.approx(10.0, abs=0.1)
    assert m["settling_time_s"] == pytest.approx(0.9, abs=0.01)  # inside +-2 % from 1.0 + 0.9 s on
    target = np.r_[np.linspace(0, 1, 1000), np.ones(5000)]
    actual = target + np.r_[np.zeros(1000), np.full(5000, 0.01)]
    assert static_error_after_holds(target, actual, RATE) == pytest.approx(0.01)


@pytest.fixture(scope="module")
def setup(wires, rig_params):
    from smasense.rig.excitation import random_amplitude_frequency
    from smasense.rig.simulate import simulate_run

    wire = wires["type1"]
    trace, _ = simulate_run(wire, rig_params, random_amplitude_frequency, RunSpec("type1", "train", 300.0), 5)
    char = trace.i_true_mA, trace.d_true_mm  # characterization data for the feedforward and inverse models
    card = run_card(wire, rig_params, RunSpec("type1", "test", 1.0), {"_target_": "x"}, 0)
    target = multisine_with_holds(12, RATE, np.random.default_rng(2), low=0.6, high=2.2)
    return wire, card, char, target


def run(setup, rig_params, controller, feedback="laser", seed=1, **kw):
    wire, card, char, target = setup
    return run_closed_loop(SimulatedRig(wire, rig_params, seed=seed), controller, target, feedback, card=card,
                           warmup_current_mA=float(np.polyval(fit_cubic_feedforward(*char), target[0])), **kw)


_FITTED: dict = {}


def _fitted(setup):
    """The offline fits, once per module (the NN inverse trains to early stopping: seconds each time)."""
    if id(setup) not in _FITTED:
        _, _, (i, d), _ = setup
        _FITTED[id(setup)] = (fit_cubic_feedforward(i, d), train_inverse_model(i, d, patience=8),
                              identify_inverse(i, d))
    return _FITTED[id(setup)]


def controllers(setup):
    wire, card, (i, d), _ = setup
    # fresh copies: a controller may keep state in its model (the Preisach inverse's relays)
    ff, nn_inverse, preisach_inverse = copy.deepcopy(_fitted(setup))
    return {
        "open_loop": PIFeedforward(0.0, 0.0, 0.0, ff, 0.0, wire.current_max_mA, 1e-3),
        "pi_feedforward": PIFeedforward(27.0, 108.0, 10.8, ff, 0.0, wire.current_max_mA, 1e-3),
        "sliding_mode_nn": SlidingModeNNInverse(nn_inverse, 4.0, 10.0, 5.0, 0.5, 5.0, 0.5, 0.0,
                                                wire.current_max_mA, 1e-3),
        "nn_direct_online": NNDirectOnline(0.0, wire.current_max_mA, 1e-3),
        "preisach_mrac": PreisachMRAC(preisach_inverse, 2.0, 2.0, 3.14, 3.14, 2.0, 0.0, wire.current_max_mA, 1e-3),
    }


def test_feedback_controllers_track_better_than_open_loop(setup, rig_params):
    results = {name: tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
               for name, out in ((n, run(setup, rig_params, c)) for n, c in controllers(setup).items())}
    for name in ("pi_feedforward", "sliding_mode_nn", "nn_direct_online", "preisach_mrac"):
        assert results[name] < results["open_loop"], results


@pytest.mark.parametrize("name", ["pi_feedforward", "sliding_mode_nn", "nn_direct_online", "preisach_mrac"])
def test_current_within_bounds_and_wire_below_its_temperature_limit(setup, rig_params, name):
    wire = setup[0]
    out = run(setup, rig_params, controllers(setup)[name])
    noise = 6 * rig_params.source_noise_rms_mA
    assert out["current_mA"].min() >= 0.0 and out["current_mA"].max() <= wire.current_max_mA + noise
    assert out["T_C"].max() < wire.max_temperature_C


def test_runner_is_deterministic(setup, rig_params):
    a = run(setup, rig_params, controllers(setup)["pi_feedforward"])
    b = run(setup, rig_params, controllers(setup)["pi_feedforward"])
    for key in ("true_mm", "current_mA", "laser_mm"):
        np.testing.assert_array_equal(a[key], b[key])


class JumpyEstimator:
    """A stand-in self-sensing model that reports an implausible jump after 3 s."""

    def __init__(self):
        self.k = 0

    def reset(self):
        self.k = 0

    def step(self, v, i):
        self.k += 1
        return (1.0 if self.k < 5000 else 2.9), True


def test_monitor_flags_implausible_estimates_and_falls_back_to_a_safe_current(setup, rig_params):
    wire = setup[0]
    monitor = PlausibilityMonitor((50.0, 150.0), (0.0, 1.0), 50.0, fallback_mA=0.0, holdoff_s=0.5, dt_s=1e-3)
    out = run(setup, rig_params, controllers(setup)["pi_feedforward"], feedback="self_sensing",
              estimator=JumpyEstimator(), monitor=monitor)
    flagged = np.flatnonzero(out["fallback"])
    assert out["monitor_flags"] >= 1 and len(flagged) >= 500  # the jump, then the hold-off
    assert flagged[0] == 5000 - 2000 - 1  # the tick of the jump (after the 2 s warm-up)
    assert np.all(out["current_mA"][flagged[1:] + 1][:400] < 1.0)  # the safe current was applied
    # inputs outside the training range are flagged too
    narrow = PlausibilityMonitor((10.0, 20.0), (0.0, 1.0), 50.0, 0.0, 0.5, 1e-3)
    assert narrow.check(1.0, 5.0, 50.0) is False  # R = 100 ohm, outside 10-20
    del wire


def test_range_and_disagreement_checks_are_debounced_and_counted_per_check():
    # R = v / i: 100 ohm in range, 200 ohm outside; the second estimate (c0 = 1 mm) agrees with 1 mm
    m = PlausibilityMonitor((90.0, 110.0), (0.0, 1.0), 50.0, 0.0, holdoff_s=0.0, dt_s=1e-3, debounce_s=0.003,
                            filter_tau_s=0.0, linear=(1.0,), linear_tolerance_mm=0.2)
    assert m.check(1.0, 5.0, 50.0)
    assert m.check(1.0, 10.0, 50.0)  # one sample outside the range: noise, not yet a flag
    assert m.check(1.0, 5.0, 50.0)
    assert m.check_counts()["R_P_range"] == 1 and m.flags == 0
    verdicts = [m.check(1.0, 10.0, 50.0) for _ in range(5)]
    assert verdicts == [True, True, True, False, False]  # flagged once it lasted longer than 3 ticks
    assert m.check_counts()["R_P_range"] == 6 and m.flags == 2
    m.reset()
    verdicts = [m.check(1.5, 5.0, 50.0) for _ in range(5)]  # disagrees with the second estimate by 0.5 mm
    assert verdicts == [True, True, True, False, False] and m.check_counts()["linear_disagreement"] == 5
    # a jump or a non-finite estimate flags at once
    m.reset()
    assert m.check(1.0, 5.0, 50.0) and not m.check(2.0, 5.0, 50.0) and m.check_counts()["step"] == 1
    assert not m.check(np.nan, 5.0, 50.0) and m.check_counts()["estimate_range"] == 1


def test_the_second_estimate_tells_heating_from_cooling_by_its_hysteresis():
    # R carries nothing (100 ohm throughout): D is a hysteresis of the thermally filtered power, a loop that the
    # same P crosses going up and coming down. R and P terms alone cannot follow it; with the Preisach plane
    # the second estimate does, and the monitor's own tick recursion gives what the calibration fitted.
    from smasense.control.monitor import linear_estimate, run_filters

    t = np.arange(0.0, 120.0, 1e-3)
    i_mA = 50.0 + 40.0 * np.sin(2 * np.pi * t / (7.0 + 3.0 * np.sin(2 * np.pi * t / 53.0)))
    v_V = i_mA * 1e-3 * 100.0
    u, tau = np.empty_like(t), 0.4  # the thermal filter of the power, as the monitor's (tau: the wire's)
    P = v_V * i_mA * 1e-3
    u[0] = P[0]
    for k in range(1, len(t)):
        u[k] = u[k - 1] + 1e-3 / (tau + 1e-3) * (P[k] - u[k - 1])
    plant = Preisach(float(u.min()), float(u.max()), 8)
    plant.weights = np.r_[np.linspace(0.05, 0.4, plant.n_hysterons), 0.0]
    d_mm = np.array([plant(x) for x in u])
    half = len(t) // 2
    train = {"v_V": v_V[:half], "i_mA": i_mA[:half], "d_mm": d_mm[:half]}
    val = {"v_V": v_V[half:], "i_mA": i_mA[half:], "d_mm": d_mm[half:]}
    args = (1e-3, 0.02, 2.0, 0.999, 0.3)
    linear = calibrate(train, val, *args)
    hyst = calibrate(train, val, *args, thermal_tau_s=tau, hysteresis_intervals=8)
    assert linear["hysteresis"] is None and len(hyst["hysteresis"]["weights_mm"]) == 36
    assert hyst["linear_val_rmse_mm"] < 0.25 * linear["linear_val_rmse_mm"]
    assert hyst["linear_tolerance_mm"] < 0.25 * linear["linear_tolerance_mm"]
    m = PlausibilityMonitor((-np.inf, np.inf), (-np.inf, np.inf), np.inf, 0.0, 0.0, 1e-3, linear=tuple(hyst["linear"]),
                            hysteresis=hyst["hysteresis"])
    second = np.empty(half)
    for k in range(half):
        m.check(0.0, val["v_V"][k], val["i_mA"][k])
        second[k] = linear_estimate(m.params, m.state)
    offline = run_filters(m.params, val["v_V"], val["i_mA"])[2]
    np.testing.assert_allclose(second, offline, rtol=0, atol=1e-12)
    assert np.sqrt(np.mean((second - val["d_mm"]) ** 2)) == pytest.approx(hyst["linear_val_rmse_mm"], rel=1e-6)


def test_the_fallback_modes_decide_the_feedback_and_the_current():
    kw = dict(holdoff_s=0.0, dt_s=1e-3, filter_tau_s=0.0, linear=(0.7,), linear_tolerance_mm=0.1,
              fallback_feedforward=(10.0, 20.0), fallback_max_mA=60.0)  # feedforward i = 10 D + 20 mA
    for mode in ("none", "feedforward", "second_estimate"):
        m = PlausibilityMonitor((90.0, 110.0), (0.0, 1.0), 1e9, 5.0, fallback=mode, **kw)
        trusted = m.check(2.0, 5.0, 50.0)  # 2 mm against a second estimate of 0.7 mm
        assert not trusted
        fb, i = m.feedback_mm(2.0, trusted), m.command_mA(80.0, 1.0, trusted)
        assert (fb, i) == {"none": (2.0, 80.0), "feedforward": (2.0, 30.0), "second_estimate": (0.7, 60.0)}[mode]
        assert m.feedback_mm(2.0, True) == 2.0 and m.command_mA(80.0, 1.0, True) == 80.0
    with pytest.raises(ValueError, match="second_estimate"):
        PlausibilityMonitor((90.0, 110.0), (0.0, 1.0), 50.0, 5.0, fallback="laser", **kw)


def test_the_closed_loop_reads_the_estimator_of_its_source(tmp_path):
    from smasense.config import compose_config
    from smasense.control.stage import estimator_models_dir
    from smasense.errors import ConfigError

    root = [f"paths.root={tmp_path}", f"paths.models={tmp_path / 'models'}"]
    sweep = compose_config("closedloop", [*root, "closedloop.estimator_source=sweep"])
    assert estimator_models_dir(sweep, "type1") == tmp_path / "models"
    agg = compose_config("closedloop", [*root, "closedloop.estimator_source=aggregate"])
    assert estimator_models_dir(agg, agg.closedloop.aggregate_wire) == tmp_path / agg.closedloop.aggregate_models_dir
    # aggregate retrains one wire's NN10: the other wires keep the sweep's (their aggregate export does not exist)
    other = next(w for w in agg.closedloop.wires if w != agg.closedloop.aggregate_wire)
    assert estimator_models_dir(agg, other) == tmp_path / "models"
    with pytest.raises(ConfigError, match="sweep, aggregate"):
        estimator_models_dir(compose_config("closedloop", [*root, "closedloop.estimator_source=laser"]), "type1")
    # the monitor is calibrated on that estimator's own training data: none there, a clear error naming it
    from smasense.control.stage import monitor_calibration
    from smasense.errors import SmasenseError

    with pytest.raises(SmasenseError, match=r"models/aggregate/processed/type1: no training data of the estimator"):
        monitor_calibration(agg, "type1", None, {"low_current": {"threshold_mA": 2.0}})


def test_closed_loop_stage_with_the_exported_estimator(smoke_models, monkeypatch):
    from smasense.config import compose_config
    from smasense.control.stage import run_stage
    from smasense.export.stage import run_stage as export

    root, common = smoke_models
    export(compose_config("export", [*common, "export.mcu.enabled=false", "export.models=[nn10]"]))
    cfg = compose_config("closedloop", [*common, "profile=smoke", "closedloop.wires=[type1]",
                                        "closedloop.estimator_source=sweep",
                                        "closedloop.controllers=[pi_feedforward]", "closedloop.gain_sets=[seed]",
                                        "baselines.required=[pi_feedforward_inverse]",
                                        "controllers.pi_feedforward.feedforward=cubic"])
    # a required inverse model that fails (the cubic, asked for, cannot beat the linear fit, nor be scored on
    # smoke's short held-out run) stops the stage with its name and where to look, after the reports that show why
    with pytest.raises(FailedFitError, match=r"pi_feedforward's cubic feedforward i\(D\) \(input D; the seed's eq. 8\) on type1: .*"
                                              r"\(see .*closed_loop.md\)"):
        run_stage(cfg)
    result = json.loads((root / "reports" / "closed_loop.json").read_text())
    # the runs side by side (closedloop.n_jobs 2) give exactly what one after another in this process gives
    with pytest.raises(FailedFitError):
        run_stage(OmegaConf.merge(cfg, {"closedloop": {"n_jobs": 1}}))
    serial = json.loads((root / "reports" / "closed_loop.json").read_text())
    assert int(cfg.closedloop.n_jobs) == 2 and serial["rmse_mm"] == result["rmse_mm"]
    assert [r["estimate_rmse_mm"] for r in serial["runs"]] == [r["estimate_rmse_mm"] for r in result["runs"]]
    runs = {(r["scenario"], r["feedback"]): r for r in result["runs"]}
    assert set(runs) == {("paper_multisine", "laser"), ("paper_multisine", "self_sensing"), ("step", "laser"),
                         ("step", "self_sensing")}
    # figures a broken loop cannot give: the laser loop tracks the target closely (the open loop on the
    # feedforward alone is ~0.4 mm off), the self-sensing runs never command less than the sensing current, the
    # wire stays within its limits, the monitor's counts add up
    laser = runs[("paper_multisine", "laser")]
    assert laser["rmse_mm"] < 0.1 and laser["estimate_rmse_mm"] > 0
    sensing = float(cfg.closedloop.sensing.min_current_mA)
    for r in result["runs"]:
        assert r["max_temperature_C"] < r["temperature_limit_C"] and r["max_current_mA"] <= 90.0 + 1.0
        if r["feedback"] == "self_sensing":
            assert r["min_current_mA"] > sensing - 1.0  # the source's noise is ~0.1 mA
            c = r["monitor_counts"]
            assert c["ticks"] == int(round(float(cfg.scenarios[r["scenario"]].duration_s) * 0.15 * 1000))
            assert 0 <= c["detected_ticks"] <= c["wrong_ticks"] <= c["ticks"]
    mon = result["monitor"]
    assert mon["runs"] == 2 and mon["ticks"] == sum(runs[(s, "self_sensing")]["monitor_counts"]["ticks"]
                                                   for s in ("paper_multisine", "step"))
    # the self-sensing runs close the loop on the estimator, not on the laser: the same rig and seed on the laser
    # give another trajectory (a self-sensing run that read the laser would repeat the laser run's figures)
    for s in ("paper_multisine", "step"):
        assert runs[(s, "self_sensing")]["rmse_mm"] != runs[(s, "laser")]["rmse_mm"]
        assert runs[(s, "self_sensing")]["estimate_rmse_mm"] != runs[(s, "laser")]["estimate_rmse_mm"]
    self_sensing_job_sees_the_estimator(cfg, runs[("paper_multisine", "self_sensing")], monkeypatch)
    md = (root / "reports" / "closed_loop.md").read_text()
    assert "Table 2" in md and "Self-sensing / laser RMSE" in md and "as a detector" in md
    assert "WARNING: failed fits" in md and "pi_feedforward" in result["inverse_models"]["type1"]
    # the tune stage's trials run this same self-sensing loop (estimator and monitor) and report the laser beside
    from smasense.control.tuning import run_stage as tune

    tuned = tune(compose_config("tune", [*common, "profile=smoke", "closedloop.estimator_source=sweep",
                                         "tune.controllers=[pi_feedforward]", "tune.n_trials=2",
                                         "tune.duration_scale=0.05"]))["pi_feedforward"]
    assert tuned["feedback"] == "self_sensing" and tuned["n_trials"] == 2
    assert 0.0 < tuned["tuning_estimate_rmse_mm"] < 1.0 and 0.0 < tuned["laser_tuning_rmse_mm"] < 1.0
    assert tuned["tuning_rmse_mm"] <= tuned["seed_tuning_rmse_mm"]


def self_sensing_job_sees_the_estimator(cfg, reported: dict, monkeypatch) -> None:
    """One of the stage's self-sensing jobs again, here, with its traces: the controller tracked the estimate (the
    target against the estimate is off by the PI's tracking error alone, the target against the true displacement
    by the estimator's error besides), the row is the stage's, and the real-time factor leaves out the JIT time."""
    import tempfile
    from pathlib import Path

    from smasense.control import stage
    from smasense.util.timing import JitExcludingTimer
    from smasense.rig.params import rig_from_config

    timers = []

    class SlowFirstCompile(JitExcludingTimer):
        """The timer of a run whose JIT took 5 s more (as a first run's compile does): the timer counts it as JIT."""

        def stop(self):
            super().stop()
            self.wall_s += 5.0
            self.jit_s += 5.0
            timers.append(self)
            return self

    monkeypatch.setattr(stage, "JitExcludingTimer", SlowFirstCompile)
    rig0 = rig_from_config(cfg.rig)
    job = stage.Job("type1", "paper_multisine", "pi_feedforward", "self_sensing", "seed")
    # the monitor in its diagnostic mode (fallback none): the smoke estimator is flagged nearly throughout, and the
    # feedforward fallback would decide the current instead of the controller
    cfg = OmegaConf.merge(cfg, {"closedloop": {"monitor": {"fallback": "none"}}})
    with tempfile.TemporaryDirectory() as tmp:
        ctx = stage.load_wire(cfg, "type1", rig0, Path(tmp))
        stage.fit_controller_models(cfg, ctx, rig0, ["pi_feedforward"])
        out, setting = stage.simulate_job(cfg, ctx, rig0, job, None)
    seen = tracking_metrics(out["target_mm"], out["estimate_mm"])["rmse_mm"]
    truth = tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
    assert seen < 0.5 * truth, (seen, truth)
    row = stage.score_run(job, out, setting, float(cfg.closedloop.warmup_s))
    # the run's seconds are the timer's without its JIT: a slow first compile does not lower the real-time factor
    (timer,) = timers
    rate_Hz = setting["rig"].sample_rate_Hz
    assert out["wall_s"] == timer.run_s and out["jit_compile_s"] == timer.jit_s >= 5.0
    simulated_s = (len(out["target_mm"]) + float(cfg.closedloop.warmup_s) * rate_Hz) / rate_Hz
    assert row["realtime_factor"] == pytest.approx(simulated_s / (timer.wall_s - timer.jit_s))
    assert row["realtime_factor"] > simulated_s / 5.0


def test_sensing_current_policy_holds_in_every_controller(setup):
    from smasense.config import compose_config
    from smasense.control.stage import build_controller, sensing_current_mA

    wire, _, char, target = setup
    c = compose_config("closedloop", ["closedloop.sensing.min_current_mA=7.5"])
    assert sensing_current_mA(c.closedloop, "laser") == 0.0
    floor = sensing_current_mA(c.closedloop, "self_sensing")
    assert floor == 7.5
    rng = np.random.default_rng(0)
    for name in c.controllers:
        ctl = build_controller(name, c.controllers[name], wire, 1e-3, char, 2.5,
                               {"feedforward": fit_cubic_feedforward(*char)}, i_min_mA=floor)
        # feedback far above the target asks every controller for as little current as it can give
        currents = [ctl.step(t, t + rng.uniform(0.5, 2.0)) for t in target[:3000]]
        currents += [ctl.step(0.0, 2.5) for _ in range(2000)]
        assert min(currents) >= floor, name
        assert max(currents) <= wire.current_max_mA, name


def test_monitor_recall_and_false_alarms_on_a_constructed_trace():
    true = np.zeros(1000)
    est = true.copy()
    est[100:200] = 0.3      # 100 wrong ticks ...
    est[300] = np.nan       # ... and a missing estimate
    flagged = np.zeros(1000, bool)
    flagged[150:260] = True  # 50 of the wrong ticks flagged, 60 fine ticks flagged
    flagged[300] = True
    counts = detector_counts(est, true, flagged)
    assert counts == {"ticks": 1000, "wrong_ticks": 101, "detected_ticks": 51, "false_alarm_ticks": 60}
    rates = detector_rates(counts)
    assert rates["monitor_recall"] == pytest.approx(51 / 101)
    assert rates["monitor_false_alarm_rate"] == pytest.approx(0.06)
    clean = detector_counts(true, true, np.zeros(1000, bool))
    assert np.isnan(detector_rates(clean)["monitor_recall"])
    total = detector_summary([counts, clean])
    assert total["monitor_recall"] == pytest.approx(51 / 101) and total["monitor_false_alarm_rate"] == pytest.approx(0.03)


def _measured(trace, card):
    """v [V] and i [mA] from the ADC counts through the run card's calibration, as ingest does."""
    volts = card["adc"]["reference_V"] / ((1 << int(card["adc"]["bits"])) - 1)
    cal = card["calibration"]
    return ({ch: cal[ch]["gain_per_V"] * volts * counts + cal[ch]["offset"]
             for ch, counts in (("v", trace.v_adc), ("i", trace.i_adc))})


class StuckEstimator:
    """A deliberately wrong self-sensing model: it reports mid-stroke whatever the wire does."""

    def reset(self):
        pass

    def step(self, v, i):
        return 1.2, True


def test_a_wrong_estimator_is_flagged_and_the_fallback_keeps_the_wire_safe(setup, rig_params):
    from smasense.rig.excitation import random_amplitude_frequency
    from smasense.rig.simulate import simulate_run

    wire, card, (i, d), target = setup
    splits = {}
    for split, seconds in (("train", 120.0), ("val", 60.0)):
        trace, _ = simulate_run(wire, rig_params, random_amplitude_frequency, RunSpec("type1", split, seconds), 8)
        m = _measured(trace, card)
        splits[split] = {"v_V": m["v"], "i_mA": m["i"], "d_mm": trace.d_true_mm}
    cal = calibrate(splits["train"], splits["val"], 1e-3, 0.02, 2.0, 0.999)
    ff = fit_cubic_feedforward(i, d)
    monitor = PlausibilityMonitor(tuple(cal["R_range_ohm"]), tuple(cal["P_range_W"]), 50.0, 5.0, 0.5, 1e-3,
                                  d_range_mm=tuple(cal["d_range_mm"]), max_stale_s=0.2, linear=tuple(cal["linear"]),
                                  linear_tolerance_mm=cal["linear_tolerance_mm"], fallback_feedforward=tuple(ff),
                                  fallback_max_mA=wire.current_max_mA)
    out = run(setup, rig_params, PIFeedforward(27.0, 108.0, 10.8, ff, 5.0, wire.current_max_mA, 1e-3),
              feedback="self_sensing", estimator=StuckEstimator(), monitor=monitor)
    rates = detector_rates(detector_counts(out["estimate_mm"], out["true_mm"], out["fallback"]))
    assert rates["monitor_recall"] >= 0.9
    noise = 6 * rig_params.source_noise_rms_mA
    assert out["current_mA"].min() >= 5.0 - noise and out["current_mA"].max() <= wire.current_max_mA + noise
    assert out["T_C"].max() < wire.max_temperature_C
    # the fallback is the open loop on the feedforward: no worse than the feedforward alone
    open_loop = run(setup, rig_params, PIFeedforward(0.0, 0.0, 0.0, ff, 5.0, wire.current_max_mA, 1e-3))
    assert (tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
            <= 1.05 * tracking_metrics(open_loop["target_mm"], open_loop["true_mm"])["rmse_mm"])


def test_preisach_model_has_return_point_memory_and_fits_a_hysteresis():
    model = Preisach(0.0, 1.0, 20)
    u = np.r_[np.linspace(0, 1, 200), np.linspace(1, 0, 200)]
    y = np.r_[np.linspace(0, 1, 200) ** 2, 1 - (1 - np.linspace(1, 0, 200)) ** 2]  # a counter-clockwise loop
    model.fit(np.tile(u, 3), np.tile(y, 3), ridge=1e-6)
    model.reset()
    out = np.array([model(x) for x in u])
    assert np.sqrt(np.mean((out - y) ** 2)) < 0.05
    model.reset()
    first = [model(x) for x in (0.0, 0.7, 0.4, 0.7)]
    assert first[3] == pytest.approx(first[1])  # back at 0.7 after a minor loop: the same output


@pytest.mark.parametrize("feedback, fallback", [("laser", "feedforward"), ("self_sensing", "feedforward"),
                                                ("self_sensing", "second_estimate")])
def test_compiled_loop_equals_the_python_runner(setup, rig_params, tmp_path, feedback, fallback):
    from smasense.export.c_build import HostModel, compile_shared
    from smasense.export.c_codegen import generate_c
    from smasense.nets.architectures import ArchSpec, SelfSensingNet
    from smasense.rig import physics as ph

    wire, card, (i, d), target = setup
    spec = ArchSpec("nn10", ("R_ohm", "P_W"), 16, "recurrent", 8, "simple")
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    net_card = {"wire": "type1", "name": "nn10", "window": {"n_samples": 10, "lag_samples": 100},
                "filter": {"window_samples": 64, "sigma_samples": 20.0}, "low_current": {"threshold_mA": 2.0,
                                                                                         "policy": "hold"},
                "normalization": {"names": ["R_ohm", "P_W"], "mean": [105.0, 0.25], "std": [6.0, 0.18]}}
    for name, text in generate_c(SelfSensingNet(spec).eval(), net_card, "sma_nn10").items():
        (tmp_path / name).write_text(text)
    host = HostModel(compile_shared(tmp_path / "sma_nn10.c", tmp_path / "m.so"), "sma_nn10", 10, 2)
    ff = fit_cubic_feedforward(i, d)
    traces = []
    for compiled in (False, True):
        monitor = PlausibilityMonitor((80.0, 130.0), (0.0, 1.0), 50.0, 0.0, 0.5, 1e-3, fallback=fallback,
                                      linear=(1.2,), linear_tolerance_mm=0.3, debounce_s=0.002,
                                      fallback_feedforward=tuple(ff), fallback_max_mA=70.0)
        rig = SimulatedRig(wire, rig_params, seed=4)
        traces.append(run_closed_loop(rig, PIFeedforward(27.0, 108.0, 10.8, ff, 0.0, wire.current_max_mA, 1e-3),
                                      target[:6000], feedback, estimator=host, monitor=monitor, card=card,
                                      warmup_current_mA=40.0, compiled=compiled,
                                      disturbance=(3000, ph.P_FPRE, rig.params[ph.P_FPRE] * 1.2)))
    python, fast = traces
    for key in ("true_mm", "laser_mm", "estimate_mm", "current_mA", "T_C", "fallback"):
        np.testing.assert_array_equal(python[key], fast[key], err_msg=key)
    assert python["monitor_flags"] == fast["monitor_flags"]
    assert python["monitor_checks"] == fast["monitor_checks"]
    if feedback == "self_sensing":
        assert 0 < python["fallback"].sum() < len(python["fallback"])  # both branches of the fallback ran


def test_the_table2_ratio_line_states_the_target_and_the_papers_figures_of_smasense_targets(monkeypatch):
    """Not figures typed into the sentence: the target and the paper's RMSEs come from where they live."""
    from smasense.control import figures
    from smasense.targets import PAPER_TABLE2, SELF_SENSING_OVER_LASER_MAX

    def row(feedback, rmse_mm):
        return {"wire": "type1", "scenario": "paper_multisine", "controller": "pi_feedforward", "gains": "seed",
                "feedback": feedback, "rmse_mm": rmse_mm, "mae_mm": rmse_mm, "pe95_mm": rmse_mm,
                "min_current_mA": 5.0, "max_current_mA": 80.0, "max_temperature_C": 70.0, "realtime_factor": 400.0}

    result = {"runs": [row("laser", 0.02), row("self_sensing", 0.03)], "paper_table2": PAPER_TABLE2}
    ss, laser = PAPER_TABLE2["self_sensing"][0], PAPER_TABLE2["laser"][0]
    assert (f"**1.50** (target <= {SELF_SENSING_OVER_LASER_MAX:g}; paper {ss:g} / {laser:g} = {ss / laser:.2f})"
            in figures.markdown(result, "type1"))
    monkeypatch.setattr(figures, "SELF_SENSING_OVER_LASER_MAX", 1.2)
    other = {"laser": (0.04, 0.0, 0.0), "self_sensing": (0.05, 0.0, 0.0)}
    assert "(target <= 1.2; paper 0.05 / 0.04 = 1.25)" in figures.markdown({**result, "paper_table2": other}, "type1")
