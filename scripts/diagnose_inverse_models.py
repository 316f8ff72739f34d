"""Why the controllers' offline inverse models lost to their linear baselines, and what beats them: held-out RMSE
[mA] in the tracked band (``baselines.inverse_band_fraction_of_stroke``) per model class and input set.

Usage: PYTHONPATH=src python scripts/diagnose_inverse_models.py [processed_wire_dir ...]

1. The class bounds: the best any function of the given inputs does (the training data's conditional mean per
   fine bin, scored on val) beside the linear fit on the same inputs: f(D); f(D, tag) with seed 001's tag (the
   sign of np.gradient(D), noise-driven) and with the dead-band tag of ``inverse_features``.
2. The quasi-static hypothesis: the same on the settled samples only (|dD/dt| below a threshold), where a
   steady-state map should hold if the dynamics were what defeated it.
3. The models: the seed's cubic, a cubic + play-operator (Prandtl-Ishlinskii) feedforward, fitted where the wire
   moves or on its settled samples only, the NN inverse on (D, tag, velocity) (the sliding-mode controller's),
   the Preisach inverse.
4. The feedforwards in the loop: laser-feedback PI + feedforward on paper_multisine (seed gains, full duration)
   with each, tracking RMSE against the true displacement [mm]: a feedforward that predicts the characterization
   current better can still track worse.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smasense.control.controllers import PIFeedforward, fit_cubic_feedforward, train_inverse_model
from smasense.control.inverse_features import (TAG_DEADBAND_FRACTION_OF_STROKE, direction_tag, filtered_velocity,
                                               play_operator)
from smasense.control.inverse_scores import score_one, tracked_band_mm
from smasense.control.preisach import identify_inverse
from smasense.nets.baselines import LinearBaseline

BAND_FRACTION_OF_STROKE = (0.1, 0.85)  # conf/pipeline.yaml baselines.inverse_band_fraction_of_stroke
DT_S = 1e-3
PLAY_RADII_FRACTION_OF_STROKE = (0.01, 0.02, 0.04, 0.08, 0.16, 0.32)  # log-spaced, inner loops to the major loop
SETTLED_MM_PER_S = 0.05


class PlayFeedforward:
    """``i(D) = cubic(D) + sum_k w_k play_{r_k}(D)``, least squares on the training samples ``fit_on``."""

    def __init__(self, i_mA: np.ndarray, d_mm: np.ndarray, fit_on: np.ndarray):
        stroke_mm = float(np.nanpercentile(d_mm, 99.9))
        self.radii = [f * stroke_mm for f in PLAY_RADII_FRACTION_OF_STROKE]
        X = self._columns(d_mm)
        use = fit_on & (d_mm >= 0.1) & (d_mm <= stroke_mm)
        c = np.linalg.lstsq(X[use], i_mA[use], rcond=None)[0]
        self.cubic, self.weights = c[:4], c[4:]

    def _columns(self, d: np.ndarray) -> np.ndarray:
        d = np.ascontiguousarray(d, float)
        return np.column_stack([d ** 3, d ** 2, d, np.ones_like(d)] + [play_operator(d, r) for r in self.radii])

    def predict(self, d: np.ndarray) -> np.ndarray:
        return self._columns(d) @ np.r_[self.cubic, self.weights]


class PlayPI(PIFeedforward):
    """PI + feedforward with a :class:`PlayFeedforward`: the plays of the target ride on the cubic's constant."""

    def __init__(self, pi: PIFeedforward, ff: PlayFeedforward):
        super().__init__(pi.kp, pi.ki, pi.ka, ff.cubic, pi.i_min_mA, pi.i_max_mA, pi.dt_s)
        self.ff, self.plays = ff, None

    def reset(self) -> None:
        super().reset()
        self.plays = None

    def step(self, target_mm: float, feedback_mm: float) -> float:
        self.plays = [target_mm] * len(self.ff.radii) if self.plays is None else self.plays
        self.plays = [max(target_mm - r, min(target_mm + r, p)) for r, p in zip(self.ff.radii, self.plays)]
        self._ff = (*self.ff.cubic[:3], self.ff.cubic[3] + float(np.dot(self.ff.weights, self.plays)))
        return super().step(target_mm, feedback_mm)


def load(p: Path, split: str) -> dict:
    t = pq.read_table(p / f"{split}.parquet", columns=["i_mA", "d_mm"])
    return {k: t.column(k).to_numpy() for k in ("i_mA", "d_mm")}


def rmse(a, b) -> float:
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)))


def bin_keys(parts: list[np.ndarray], edges: list[np.ndarray]) -> np.ndarray:
    key = np.zeros(len(parts[0]), dtype=np.int64)
    for x, e in zip(parts, edges):
        key = key * (len(e) + 1) + np.digitize(x, e)
    return key


def floor_and_linear(xs_tr, y_tr, xs_va, y_va, edges) -> tuple[float, float]:
    """(conditional-mean floor, linear fit) RMSE on val for the inputs ``xs`` (lists of columns)."""
    k_tr, k_va = bin_keys(xs_tr, edges), bin_keys(xs_va, edges)
    uniq, inv = np.unique(k_tr, return_inverse=True)
    means = np.bincount(inv, y_tr) / np.bincount(inv)
    pos = np.clip(np.searchsorted(uniq, k_va), 0, len(uniq) - 1)
    pred = np.where(uniq[pos] == k_va, means[pos], y_tr.mean())
    lin = LinearBaseline.fit(np.c_[tuple(xs_tr)], y_tr).predict(np.c_[tuple(xs_va)])
    return rmse(pred, y_va), rmse(lin, y_va)


def class_bounds(train: dict, val: dict, band: tuple[float, float], stroke_mm: float) -> None:
    d_edges = np.linspace(band[0], band[1], 201)
    tags = {"gradient tag (seed 001)": lambda d: np.where(np.gradient(d) >= 0, 1.0, -1.0),
            "dead-band tag": lambda d: direction_tag(d, TAG_DEADBAND_FRACTION_OF_STROKE * stroke_mm)}
    speed_tr = np.abs(filtered_velocity(train["d_mm"], 0.1, DT_S))
    speed_va = np.abs(filtered_velocity(val["d_mm"], 0.1, DT_S))
    for name, settled in [("all in band", np.inf), ("settled |dD/dt| < 0.05 mm/s", 0.05)]:
        m_tr = (train["d_mm"] >= band[0]) & (train["d_mm"] <= band[1]) & (speed_tr < settled)
        m_va = (val["d_mm"] >= band[0]) & (val["d_mm"] <= band[1]) & (speed_va < settled)
        d_tr, d_va, y_tr, y_va = train["d_mm"][m_tr], val["d_mm"][m_va], train["i_mA"][m_tr], val["i_mA"][m_va]
        fl, lin = floor_and_linear([d_tr], y_tr, [d_va], y_va, [d_edges])
        cubic = rmse(np.polyval(np.polyfit(d_tr, y_tr, 3), d_va), y_va)  # a steady-state map fitted on them
        print(f"  {name} (n={m_va.sum()}): f(D) floor {fl:.2f} mA (200 bins), least-squares cubic {cubic:.2f} mA, "
              f"linear {lin:.2f} mA, cubic/linear {cubic / lin:.2f}")
        for tag_name, tag in tags.items():
            t_tr, t_va = tag(train["d_mm"])[m_tr], tag(val["d_mm"])[m_va]
            fl, lin = floor_and_linear([d_tr, t_tr], y_tr, [d_va, t_va], y_va, [d_edges, np.array([0.0])])
            print(f"    f(D, {tag_name}) floor {fl:.2f} mA, linear on (D, tag) {lin:.2f} mA, floor/linear {fl / lin:.2f}"
                  + (f"; tag flips {np.sum(np.diff(tag(train['d_mm'])) != 0) * 1.0 / (len(train['d_mm']) * DT_S):.2f}/s"
                     if name == "all in band" else ""))


def main() -> None:
    for wire in [Path(p) for p in sys.argv[1:]] or [Path("/work/main/data/processed/type1")]:
        train, val = load(wire, "train"), load(wire, "val")
        band = tracked_band_mm(train, BAND_FRACTION_OF_STROKE)
        stroke_mm = float(np.nanpercentile(train["d_mm"], 99.9))
        print(f"{wire}: band {band[0]:.2f}-{band[1]:.2f} mm")
        print(" 1-2. class bounds (conditional mean per bin) beside the linear fit on the same inputs, val:")
        class_bounds(train, val, band, stroke_mm)
        print(" 3. the models, val, tracked band:")
        settled = np.abs(filtered_velocity(train["d_mm"], 0.1, DT_S)) < SETTLED_MM_PER_S
        play_fits = {"cubic + plays, where it moves": lambda: PlayFeedforward(train["i_mA"], train["d_mm"],
                                                                             np.ones(len(settled), bool)),
                     "cubic + plays, settled samples": lambda: PlayFeedforward(train["i_mA"], train["d_mm"], settled)}
        fits = {"cubic feedforward (seed)": ("feedforward", lambda: fit_cubic_feedforward(train["i_mA"], train["d_mm"])),
                **{k: ("play", fit) for k, fit in play_fits.items()},  # score_play: baselines on D, as the Preisach
                "NN inverse (D, tag, velocity)": ("nn_inverse", lambda: train_inverse_model(train["i_mA"], train["d_mm"])),
                "Preisach inverse (N=40)": ("preisach", lambda: identify_inverse(train["i_mA"], train["d_mm"], 40))}
        feedforwards = {}
        for name, (kind, fit) in fits.items():
            t0 = time.perf_counter()
            model = fit()
            if isinstance(model, PlayFeedforward):
                feedforwards[name] = model
                s = score_play(model, train, val, band)
            else:
                s = score_one(kind, model, train, val, "val", 0.2, band)
            base = s["baselines_rmse_mA"]
            print(f"  {name:32s} fit {time.perf_counter() - t0:5.0f} s  n={s['samples']:6d}  model {s['val_rmse_mA']:5.2f}  "
                  f"linear {base['linear']:5.2f}  constant {base['constant']:5.2f}  model/linear "
                  f"{s['verdict']['vs_linear']:.2f}  {'passes' if s['verdict']['passed'] else 'FAILS'}", flush=True)
        print(" 4. the feedforwards in the loop (seed gains, laser feedback, the true displacement):")
        tracking(wire, feedforwards)


def score_play(model: PlayFeedforward, train: dict, val: dict, band) -> dict:
    """A play feedforward's val RMSE beside the baselines on D (``score_one``'s, the model run over the sequence)."""
    from smasense.control import inverse_scores
    inverse_scores.INVERSE_MODELS["_play"] = ("pi_feedforward", "play", lambda m, d: d[:, None],
                                              lambda m, d: m.predict(d))
    try:
        return score_one("_play", model, train, val, "val", 0.2, band)
    finally:
        del inverse_scores.INVERSE_MODELS["_play"]


def tracking(wire: Path, feedforwards: dict) -> None:
    from smasense.config import compose_config
    from smasense.control import stage
    from smasense.rig.params import rig_from_config

    cfg = compose_config("closedloop", ["profile=full", f"paths.processed={wire.parent}"])
    rig0 = rig_from_config(cfg.rig)
    ctx = stage.load_wire(cfg, wire.name, rig0, None)
    job = stage.Job(wire.name, "paper_multisine", "pi_feedforward", "laser", "seed")
    build = stage.build_controller
    for name, ff in {"cubic feedforward (seed)": None, **feedforwards}.items():
        stage.build_controller = build if ff is None else (lambda *a, _ff=ff, **k: PlayPI(build(*a, **k), _ff))
        try:
            out, setting = stage.simulate_job(cfg, ctx, rig0, job, None)
        finally:
            stage.build_controller = build
        row = stage.score_run(job, out, setting, float(cfg.closedloop.warmup_s))
        print(f"  {name:32s} PI + feedforward, laser, paper_multisine: RMSE {row['rmse_mm']:.4f} mm, "
              f"static error {row['static_error_mm']:.4f} mm", flush=True)


if __name__ == "__main__":
    main()
