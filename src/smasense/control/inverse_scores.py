"""The controllers' inverse models beside the two trivial predictors, on held-out data.

Three controllers fit an inverse model (displacement -> current) offline to the wire's characterization
(training) data: PI + feedforward its feedforward i(D) (:func:`choose_feedforward`: the seed's cubic where it
clearly beats the least-squares line, else that line, the linear baseline itself), the sliding-mode controller
its tansig network (seed 001) on displacement, direction tag and velocity, Preisach MRAC its inverse Preisach
model (seed 004). Each is scored on the held-out split (``baselines.judge_split``) beside
the training-mean current and a linear least-squares fit on the same inputs (:mod:`smasense.nets.baselines`):
the signals the model is given (D; for the network also its tag and velocity), not the memory a model keeps of
their history (the Preisach hysterons). Each is judged like every model of the pipeline: a model that
does not clearly beat the better baseline is a failed fit, warned in the report, and an error for the
inverse models named in ``baselines.required`` (``<controller>_inverse``). The NN-direct controller (seed 003)
fits nothing offline: its network starts from small random weights and learns online, so it has no row.

The Preisach inverse is identified on every ``PREISACH_STEP``-th sample (``identify_inverse``) and is a model
of that sequence: it is scored on the held-out data at the same step, its hysterons run from reset.

Scored where the controllers use the models: a controller evaluates its inverse model at the target, and the
closed-loop targets lie in ``baselines.inverse_band_fraction_of_stroke`` x the wire's stroke. Below that the
wire rests near 0 mm at any current up to the start of the transformation (on type 1, 5-60 mA at D < 0.1 mm:
half of the held-out samples), where no function of D, model or baseline, can predict the current. Every model
runs over the whole held-out sequence (its direction tag and hysterons see the full history) and only the
in-band samples are scored; the baselines are fitted to the in-band training samples and scored on the same
held-out samples.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping

import numpy as np

from smasense.control.controllers import fit_cubic_feedforward, fit_linear_feedforward
from smasense.errors import ConfigError
from smasense.nets import baselines as bl

log = logging.getLogger(__name__)
PREISACH_STEP = 100  # identify_inverse's default step (the model's sample rate)


def _rmse_mA(pred: np.ndarray, true: np.ndarray) -> float:
    return float(np.sqrt(np.mean((np.asarray(pred, float) - np.asarray(true, float)) ** 2)))


def _preisach_run(inverse, d_mm: np.ndarray) -> np.ndarray:
    inverse.reset()
    out = np.array([inverse(float(u)) for u in d_mm])
    inverse.reset()
    return out


# fitted-model key (control.stage's ``WireContext.fitted``) -> (controller, what the model is, its inputs as a
# feature matrix (what the linear baseline is fitted on), its prediction), both over a whole displacement sequence
INVERSE_MODELS = {
    "feedforward": ("pi_feedforward", "cubic feedforward i(D) (input D; the seed's eq. 8)",
                    lambda model, d: d[:, None], lambda model, d: np.polyval(model, d)),
    "nn_inverse": ("sliding_mode_nn", "tansig NN inverse i(D, direction, dD/dt) (inputs D, direction tag, velocity)",
                   lambda model, d: model.features(d), lambda model, d: model.predict(d)),
    "preisach": ("preisach_mrac", f"inverse Preisach i(D history) (input D, every {PREISACH_STEP}th sample)",
                 lambda model, d: d[:, None], _preisach_run),
}


def tracked_band_mm(train: Mapping[str, np.ndarray], band_fraction_of_stroke) -> tuple[float, float]:
    """The displacements the controllers are asked to track [mm]: the band's fractions of the wire's stroke
    (the 99.9th percentile of the training displacement, as ``control.stage.load_wire`` defines it)."""
    lo, hi = (float(f) for f in band_fraction_of_stroke)
    if not 0.0 <= lo < hi:
        raise ConfigError(f"baselines.inverse_band_fraction_of_stroke {list(band_fraction_of_stroke)}: need 0 <= low < high")
    stroke_mm = float(np.nanpercentile(np.asarray(train["d_mm"], float), 99.9))
    return lo * stroke_mm, hi * stroke_mm


def score_one(kind: str, model, train: Mapping[str, np.ndarray], held_out: Mapping[str, np.ndarray],
              split: str, min_improvement: float, band_mm: tuple[float, float] = (-np.inf, np.inf)) -> dict:
    """One inverse model's held-out RMSE [mA] beside its baselines, and its verdict, over the held-out samples
    whose displacement lies in ``band_mm`` (the model runs over the whole sequence)."""
    controller, what, inputs, predict = INVERSE_MODELS[kind]
    step = PREISACH_STEP if kind == "preisach" else 1
    d_tr, i_tr = np.asarray(train["d_mm"], float)[::step], np.asarray(train["i_mA"], float)[::step]
    d, i = np.asarray(held_out["d_mm"], float)[::step], np.asarray(held_out["i_mA"], float)[::step]
    x_tr, x = inputs(model, d_tr), inputs(model, d)  # features from the whole sequences
    in_tr, in_band = (d_tr >= band_mm[0]) & (d_tr <= band_mm[1]), (d >= band_mm[0]) & (d <= band_mm[1])
    if in_tr.sum() < 10 or in_band.sum() < 10:
        # not a score: flagged like a failed fit (an error where the model is required), never a plain number
        return {"controller": controller, "model": what, "judged_on": split, "samples": int(in_band.sum()),
                "band_mm": [float(band_mm[0]), float(band_mm[1])],
                "unscored": f"{in_tr.sum()} training and {in_band.sum()} {split} samples in the tracked band "
                            f"{band_mm[0]:.2f}-{band_mm[1]:.2f} mm, too few to score it",
                "verdict": {"passed": False}}
    fitted = {"constant": bl.ConstantBaseline.fit(x_tr[in_tr], i_tr[in_tr]),
              "linear": bl.LinearBaseline.fit(x_tr[in_tr], i_tr[in_tr])}
    base = {name: _rmse_mA(b.predict(x[in_band]), i[in_band]) for name, b in fitted.items()}
    model_mA = _rmse_mA(np.asarray(predict(model, d))[in_band], i[in_band])
    return {"controller": controller, "model": what, "judged_on": split, "samples": int(in_band.sum()),
            "band_mm": [float(band_mm[0]), float(band_mm[1])],
            f"{split}_rmse_mA": model_mA, "baselines_rmse_mA": base,
            "verdict": bl.verdict(model_mA, base, min_improvement)}


FEEDFORWARDS = ("auto", "cubic", "linear")  # controllers.pi_feedforward.feedforward


def choose_feedforward(kind: str, train: Mapping[str, np.ndarray], held_out: Mapping[str, np.ndarray],
                       b) -> tuple[np.ndarray, str]:
    """The PI controller's feedforward ``i(D)`` (polynomial coefficients, highest power first) and which it is,
    ``"cubic"`` or ``"linear"``.

    ``cubic``: the seed's eq. (8) fit (``fit_cubic_feedforward``); ``linear``: the least-squares line through the
    training samples in the tracked band, the linear baseline itself; ``auto``: the cubic where it clearly beats
    its baselines on ``baselines.judge_split`` (``score_one``'s verdict), else the line. A model that does not
    beat the line is a failed fit: it is warned (``failed_fits``) and not used; the loop runs on the line, whose
    in-loop tracking ``reports/closed_loop.md`` shows (on the simulated wires within a few % of the cubic's, better
    on some wire and scenario, worse on others)."""
    if kind not in FEEDFORWARDS:
        raise ConfigError(f"unknown feedforward '{kind}' (controllers.pi_feedforward.feedforward); "
                          f"choices: {', '.join(FEEDFORWARDS)}")
    i_mA, d_mm = np.asarray(train["i_mA"], float), np.asarray(train["d_mm"], float)
    band_mm = tracked_band_mm(train, b.inverse_band_fraction_of_stroke)
    if kind != "linear":
        cubic = fit_cubic_feedforward(i_mA, d_mm)
        if kind == "cubic" or score_one("feedforward", cubic, train, held_out, bl.judge_split(b),
                                        float(b.min_improvement), band_mm)["verdict"]["passed"]:
            return cubic, "cubic"
    return fit_linear_feedforward(i_mA, d_mm, band_mm), "linear"


def _baseline_in_use(score: dict, cubic: dict) -> dict:
    """The score of a feedforward that is the linear baseline itself: shown, with the cubic it replaced, never
    judged (a baseline cannot beat itself; it is what a failed fit falls back to)."""
    split = score["judged_on"]
    if "unscored" in cubic:
        why = "because the seed's cubic cannot be scored (too few samples in the band)"
    elif cubic["verdict"]["passed"]:
        why = "as configured (feedforward: linear)"
    else:
        why = "because the seed's cubic does not clearly beat it"
    out = {**score, "model": f"least-squares line i(D) (input D): the linear baseline itself, in use {why}",
           "verdict": {**score["verdict"], "passed": None, "baseline_in_use": "linear"}}
    if "unscored" not in cubic:
        out["seed_cubic"] = {f"{split}_rmse_mA": cubic[f"{split}_rmse_mA"], "verdict": cubic["verdict"]}
    return out


def score_fitted(fitted: Mapping, train: Mapping[str, np.ndarray], held_out: Mapping[str, np.ndarray], b,
                 feedforward_kind: str = "cubic") -> dict:
    """``{controller: score}`` for every inverse model a wire's controllers fitted (``fitted``: control.stage's
    per-wire dict, keyed ``"feedforward"``, ``("nn_inverse", hidden)``, ``("preisach", n_intervals)``);
    ``feedforward_kind``: which feedforward ``fitted["feedforward"]`` is (:func:`choose_feedforward`)."""
    split, margin = bl.judge_split(b), float(b.min_improvement)
    band_mm = tracked_band_mm(train, b.inverse_band_fraction_of_stroke)
    out = {}
    for key, model in fitted.items():
        kind = key[0] if isinstance(key, tuple) else key
        if kind in INVERSE_MODELS:
            score = score_one(kind, model, train, held_out, split, margin, band_mm)
            if kind == "feedforward" and feedforward_kind == "linear":
                cubic = fit_cubic_feedforward(np.asarray(train["i_mA"], float), np.asarray(train["d_mm"], float))
                score = _baseline_in_use(score, score_one(kind, cubic, train, held_out, split, margin, band_mm))
            out[score["controller"]] = score
    return out


def failed_fits(scores: Mapping[str, Mapping[str, dict]]) -> list[tuple[str, str]]:
    """``(<controller>_inverse, message)`` for every inverse model that does not clearly beat its baselines."""
    out = []
    for wire, by_controller in scores.items():
        for controller, s in by_controller.items():
            if "unscored" in s:
                out.append((f"{controller}_inverse", f"{controller}'s {s['model']} on {wire}: {s['unscored']}"))
            elif s["verdict"].get("baseline_in_use"):
                cubic = s.get("seed_cubic")
                if cubic is not None and not cubic["verdict"]["passed"]:  # warned; not in use, so never required
                    out.append((f"{controller}_cubic_not_used", (
                        f"{controller}'s cubic feedforward i(D) (the seed's eq. 8) on {wire}: {s['judged_on']} RMSE "
                        f"{cubic[s['judged_on'] + '_rmse_mA']:.2f} mA does not beat its linear baseline "
                        f"({s['baselines_rmse_mA']['linear']:.2f} mA) by {100 * cubic['verdict']['min_improvement']:g} %: "
                        f"a failed fit, not used (the loop's feedforward is that linear baseline)")))
            elif not s["verdict"]["passed"]:
                split = s["judged_on"]
                out.append((f"{controller}_inverse", (
                    f"{controller}'s {s['model']} on {wire}: {split} RMSE {s[f'{split}_rmse_mA']:.2f} mA does not beat "
                    f"its baselines by {100 * s['verdict']['min_improvement']:g} % (linear least squares "
                    f"{s['baselines_rmse_mA']['linear']:.2f} mA, training-mean constant "
                    f"{s['baselines_rmse_mA']['constant']:.2f} mA): a failed fit")))
    return out


def _verdict_cell(s: dict) -> str:
    """The table's verdict: the model's, or, for the linear baseline in use, the cubic it replaced."""
    if not s["verdict"].get("baseline_in_use"):
        return bl.warn_mark(s["verdict"]["passed"])
    cubic = s.get("seed_cubic")
    if cubic is None:
        return "the baseline, in use (the seed's cubic: not scored)"
    rmse_mA = cubic[f"{s['judged_on']}_rmse_mA"]
    return (f"the baseline, in use (the seed's cubic: {rmse_mA:.2f} mA, {cubic['verdict']['vs_linear']:.3f} x "
            f"linear, {bl.warn_mark(cubic['verdict']['passed'])}: not used)")


def markdown(scores: Mapping[str, Mapping[str, dict]], failed: list[tuple[str, str]]) -> str:
    """The section of ``closed_loop.md``: each inverse model beside its baselines."""
    lines = ["## The controllers' inverse models beside trivial baselines", ""]
    if failed:
        lines += ["> **WARNING: failed fits** (an inverse model that does not clearly beat a trivial baseline):", ">"]
        lines += [f"> - {msg}" for _, msg in failed] + [""]
    lines += ["Fitted offline on the wire's training data, scored on held-out data beside the training-mean current "
              "and a linear least-squares fit on the same inputs (`smasense.control.inverse_scores`), over the "
              "samples whose displacement lies in the band the controllers track (column band). The NN-direct "
              "controller (seed 003) fits nothing offline (it learns online from random weights).", "",
              "| wire | controller | inverse model | split | RMSE [mA] | constant [mA] | linear [mA] | "
              "model / linear | beats baselines | band [mm] |", "|---|---|---|---|---:|---:|---:|---:|---|---|"]
    for wire, by_controller in scores.items():
        for controller, s in by_controller.items():
            split = s["judged_on"]
            if "unscored" in s:
                lines.append(f"| {wire} | {controller} | {s['model']} | {split} | not scored: {s['unscored']} "
                             f"| - | - | - | **NOT SCORED** | {s['band_mm'][0]:.2f}-{s['band_mm'][1]:.2f} |")
                continue
            lines.append(f"| {wire} | {controller} | {s['model']} | {split} | {s[f'{split}_rmse_mA']:.2f} | "
                         f"{s['baselines_rmse_mA']['constant']:.2f} | {s['baselines_rmse_mA']['linear']:.2f} | "
                         f"{s['verdict']['vs_linear']:.2f} | {_verdict_cell(s)} | "
                         f"{s['band_mm'][0]:.2f}-{s['band_mm'][1]:.2f} |")
    return "\n".join(lines) + "\n"


def check(scores: Mapping[str, Mapping[str, dict]], b, report_path) -> None:
    """Warn every failed fit; raise for those ``baselines.required`` names (after the reports: they show why)."""
    failed = failed_fits(scores)
    for _, msg in failed:
        log.warning("%s", msg)
    gated = [msg for name, msg in failed if name in set(b.required)]
    if gated:
        raise bl.FailedFitError("; ".join(gated) + f" (see {report_path})")
