"""The ``calibrate`` stage: one shared self-sensing model, calibrated to any wire in seconds.

``python pipelines/calibrate.py`` (the DVC stage):

1. the shared model (NN10's architecture) trained on ``calibrate.shared_wires`` and
   ``calibrate.extra_training_wires`` (training only: not scored below) in wire-normalized units
   (:mod:`smasense.features.wire_normalization`); the held-out ``calibrate.validation_wires`` and
   ``calibrate.blind_wires`` never enter its training or its input standardization;
2. per wire, the reference: NN10 trained from scratch on the wire's full training log (the sweep's or the
   crosswire stage's model where it exists, else trained here);
3. per wire, a learning curve: test RMSE of zero-shot (run card + cold-resistance reading only) and of
   few-shot calibrations on 15/30/60/120 s of laser data, for two recordings: the calibration excitation
   (:func:`calibration_current`) and the first seconds of a random characterization log; beside the
   training-mean and linear least-squares baselines fitted on the same seconds, the other few-shot method
   (``calibrate.compared_few_shot``) on the same recording, and the reference;
4. what each normalization buys (leave-one-wire-out nearest-neighbour error for each variant) and the
   normalized loops of every wire in one figure;
5. the calibrated export of every wire (``models/calibrate/exports/<wire>/``) with parity, and the shared
   model's embedded cost beside NN10's on the emulated Cortex-M7.

``python pipelines/calibrate.py wire=<name> seconds=<s>``: one wire's calibration (``seconds=0``: zero-shot)
and its calibrated export, with the shared model the stage trained (scored on the wire's test split);
``wire=<name> seconds=0 R_cold_ohm=<reading>``: a new wire with only its run card and a cold-resistance reading
(no logs): the zero-shot export, unscored (:func:`zero_shot_from_reading`).
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import torch
from omegaconf import DictConfig, OmegaConf

from smasense.config import CALIBRATED_EXPORT, compose_config, stage_params
from smasense.errors import ConfigError, SmasenseError
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FeatureSettings, load_spec, process_run
from smasense.features.wire_normalization import VARIANTS, WireCard, WireConstants
from smasense.logs.calibration import card_to_physical
from smasense.logs.ingest import read_interim
from smasense.util.io import atomic_write_bytes
from smasense.util.parallel import map_jobs
from smasense.nets.architectures import ArchSpec
from smasense.nets.baselines import FailedFitError
from smasense.nets.shared import (Calibration, WireSplit, check_held_out, fit_calibration, fit_shared_normalization,
                                  load_shared, load_wire_split, normalized_split, pooled_dataset, predict_mm,
                                  train_shared)
from smasense.nets.train import load_net, rmse

log = logging.getLogger(__name__)


# After the major loop (which ends at the floor) the excitation repeats these targets: "upper" a level in the
# upper half of the current range, "lower" one in the lower half, "floor" the sensing floor (``low``).
EXCITATION_CYCLE = ("lower", "upper", "lower", "upper", "floor")


def calibration_current(duration_s: float, sample_rate_Hz: float, rng: np.random.Generator, low: float, high: float,
                        frequency_min_Hz: float, frequency_max_Hz: float) -> np.ndarray:
    """The excitation to record for a calibration: one major loop, then half-cosine transitions to the targets
    of :data:`EXCITATION_CYCLE`, at random levels and rates.

    Why: the major loop (``low`` -> ``high`` -> ``low`` at the band's middle rate, geometric mean) covers the
    whole stroke within the first minute (the first 60 s of the random characterization signal may never leave
    the cold state, and fast transitions never reach the hot end: scripts/few_shot_diagnosis.py). Each floor
    -> lower heats the cold wire to a level below the transformation: its resistance rises with its
    temperature while the strain stays zero, which a cooling to the same current (still partly transformed:
    hysteresis) does not show; without it a calibration moves the cold state's estimate (flexinol_100um, 60 s
    of the former excitation: 0.25 mm where the laser reads 0, at p = 0.5 on its test log; 60 s few-shot /
    per-wire NN10 3.05 -> 2.00 with this order, same method: scripts/few_shot_adaptation.py, "gradient"), so
    it comes right after the major loop, inside the first minute of the slowest wires. lower -> upper -> lower -> upper heats and cools
    through the transformation with partial loops (the random levels inside each half) at rates across the
    band (give the wire's characterization band: the rates the model is used at). It starts at ``low``: the
    cold-resistance reading comes first."""
    n = int(round(duration_s * sample_rate_Hz))
    out, level, k, step = np.empty(n), low, 0, 0
    log_f = np.log([frequency_min_Hz, frequency_max_Hz])
    mid = 0.5 * (low + high)
    major_loop = [(high, np.mean(log_f)), (low, np.mean(log_f))]
    draw = {"upper": lambda: rng.uniform(mid, high), "lower": lambda: rng.uniform(low, mid), "floor": lambda: low}
    while k < n:
        if major_loop:
            target, log_rate = major_loop.pop(0)
        else:
            target = draw[EXCITATION_CYCLE[step % len(EXCITATION_CYCLE)]]()
            log_rate = rng.uniform(*log_f)
            step += 1
        m = max(1, int(round(sample_rate_Hz / (2.0 * np.exp(log_rate)))))
        segment = level + (target - level) * 0.5 * (1.0 - np.cos(np.pi * np.arange(1, m + 1) / m))
        take = min(m, n - k)
        out[k:k + take] = segment[:take]
        k, level = k + take, target
    return out


# --------------------------------------------------------------------------------------------- wires and data
def check_wire_known(cfg: DictConfig, wire: str) -> None:
    if wire not in cfg.wires:
        raise ConfigError(f"calibrate: unknown wire '{wire}'; known: {', '.join(sorted(cfg.wires))} "
                          "(add conf/wire/<name>.yaml and compose it under `wires` in conf/pipeline.yaml)")


def wire_card(cfg: DictConfig, wire: str, ambient_C: float) -> WireCard:
    from smasense.rig.params import wire_from_config

    check_wire_known(cfg, wire)
    return WireCard.from_wire(wire_from_config(cfg.wires[wire], ambient_C=ambient_C), ambient_C)


def run_card_ambient_C(interim_wire: Path) -> float:
    """The ambient temperature the wire's run cards state (every run of a wire on one rig)."""
    cards = [read_interim(p)[1] for p in sorted(Path(interim_wire).glob("*.parquet"))]
    if not cards:
        raise SmasenseError(f"{interim_wire}: no interim runs (simulate and ingest the wire first)")
    return float(cards[0]["ambient_temperature_C"])


def processed_dir(cfg: DictConfig, wire: str) -> Path:
    d = Path(cfg.paths.processed) / wire
    load_spec(d)  # a clear error if missing
    return d


def record_calibration(cfg: DictConfig, wire: str, seconds: float, spec: dict, card: WireCard) -> WireSplit:
    """``seconds`` of the calibration excitation on the simulated rig, through the rig's calibration and the
    feature pipeline (as ingest and preprocess would), in wire-normalized units."""
    from hydra.utils import instantiate

    from smasense.rig.model import SimulatedRig
    from smasense.rig.params import rig_from_config, wire_from_config

    c = cfg.calibrate
    rig = rig_from_config(cfg.rig)
    wire_p = wire_from_config(cfg.wires[wire], ambient_C=rig.ambient_C)
    seq = np.random.SeedSequence(int(c.recording.seed), spawn_key=(sum(map(ord, wire)),))
    excitation_seq, noise_seq = seq.spawn(2)
    band_Hz = [wire_p.char_frequency_min_Hz if c.recording.frequency_min_Hz is None else c.recording.frequency_min_Hz,
               wire_p.char_frequency_max_Hz if c.recording.frequency_max_Hz is None else c.recording.frequency_max_Hz]
    current = instantiate(c.recording.excitation)(seconds, rig.sample_rate_Hz, np.random.default_rng(excitation_seq),
                                                  low=wire_p.char_current_min_mA, high=wire_p.char_current_max_mA,
                                                  frequency_min_Hz=float(band_Hz[0]), frequency_max_Hz=float(band_Hz[1]))
    trace = SimulatedRig(wire_p, rig, seed=noise_seq).run(current)
    run_card = {"adc": {"bits": rig.adc_bits, "reference_V": rig.adc_reference_V}, "calibration": rig.calibration()}
    n = len(trace)
    table = pa.table({"t_s": np.arange(n) / rig.sample_rate_Hz, "segment": np.zeros(n, np.int32),
                      "v_V": card_to_physical(run_card, "v", trace.v_adc),
                      "i_mA": card_to_physical(run_card, "i", trace.i_adc),
                      "d_mm": card_to_physical(run_card, "laser", trace.laser_adc)})
    settings = FeatureSettings.from_config(OmegaConf.create({
        "sample_rate_Hz": spec["sample_rate_Hz"], "window": spec["window"], "low_current": spec["low_current"],
        "filter": {k: spec["filter"][k] for k in ("window_samples", "sigma_samples")}}))
    cols = process_run(table, settings)
    cols["run_id"] = np.full(n, f"{wire}_calibration")
    return normalized_split(cols, card, spec, str(cfg.calibrate.normalization), f"{wire} calibration recording")


def check_recording(rec: WireSplit, seconds: float, c: DictConfig) -> None:
    """Too little data is an error, not a silently bad calibration."""
    if seconds < float(c.min_seconds):
        raise SmasenseError(f"calibrate: {seconds:g} s of laser data is too little; at least "
                            f"calibrate.min_seconds = {c.min_seconds:g} s (one heating and one cooling)")
    strain = rec.strain[rec.ends]
    if len(rec.ends) == 0 or np.ptp(strain) < float(c.min_strain_range_pct):
        raise SmasenseError(f"calibrate: the {seconds:g} s recording of {rec.wire} moves the wire by "
                            f"{np.ptp(strain) if len(strain) else 0:.2f} % strain, less than calibrate.min_strain_range_pct "
                            f"= {c.min_strain_range_pct:g} %: it never left the cold state; record longer")


# --------------------------------------------------------------------------------------------- baselines
def window_inputs(split: WireSplit) -> np.ndarray:
    """Every window's inputs, all its samples side by side (what the network reads), one row per window."""
    return split.x[split.ends[:, None] - split.window.offsets[None, :]].reshape(len(split.ends), -1)


def baseline_rmse_mm(train: WireSplit, test: WireSplit) -> dict[str, float]:
    """The trivial baselines on the same data (smasense.nets.baselines): training mean, and linear least
    squares on the window's inputs (issue 11: the window's R and P, here in the wire-normalized units)."""
    from smasense.nets.baselines import ConstantBaseline, LinearBaseline

    x_tr, y_tr = window_inputs(train), train.d_mm[train.ends]
    x_te, y_te = window_inputs(test), test.d_mm[test.ends]
    return {"training_mean": rmse(ConstantBaseline.fit(x_tr, y_tr).predict(x_te), y_te),
            "linear": rmse(LinearBaseline.fit(x_tr, y_tr).predict(x_te), y_te)}


def as_verdict_baselines(baselines_rmse_mm: dict[str, float]) -> dict[str, float]:
    """:func:`baseline_rmse_mm`'s figures under the names smasense.nets.baselines judges by."""
    return {"constant": baselines_rmse_mm["training_mean"], "linear": baselines_rmse_mm["linear"]}


def few_shot_verdict(model_rmse_mm: float, baselines_rmse_mm: dict[str, float], b) -> dict:
    """A calibrated model beside the baselines fitted on its own seconds, both on the test split (the split the
    learning curves score: the few-shot fits never see it, and choose nothing on it)."""
    from smasense.nets import baselines as bl

    return {**bl.verdict(model_rmse_mm, as_verdict_baselines(baselines_rmse_mm), float(b.min_improvement)),
            "judged_on": "test"}


def curve_failed_fit_message(what: str, model_rmse_mm: float, baselines_rmse_mm: dict[str, float], b) -> str:
    """The failed-fit message of a calibrated model judged by :func:`few_shot_verdict`."""
    from smasense.nets import baselines as bl

    return bl.failed_fit_message(what, model_rmse_mm, as_verdict_baselines(baselines_rmse_mm),
                                 float(b.min_improvement), "test")


# --------------------------------------------------------------------------------------------- normalization
def nearest_neighbour_transfer(data: dict[str, WireSplit], train_wires: list[str], test_wire: str,
                               n_fit: int = 20000, n_test: int = 5000) -> float:
    """RMSE [% of the test wire's stroke] of a 5-nearest-neighbour regression of the target on the current
    sample's (standardized) inputs, fitted on ``train_wires`` and applied to ``test_wire``: how well the
    wires' input-output maps coincide, without any network."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(0)
    fit = [(s.x[e], s.strain[e]) for s in (data[w] for w in train_wires)
           for e in [rng.choice(s.ends, min(n_fit, len(s.ends)), replace=False)]]
    X = np.concatenate([f[0] for f in fit])
    y = np.concatenate([f[1] for f in fit])
    mu, sd = X.mean(0), X.std(0)
    t = data[test_wire]
    e = rng.choice(t.ends, min(n_test, len(t.ends)), replace=False)
    _, idx = cKDTree((X - mu) / sd).query((t.x[e] - mu) / sd, k=5)
    pred_mm = y[idx].mean(1) * t.D_scale_mm
    true_mm = t.d_mm[e]
    return 100.0 * rmse(pred_mm, true_mm) / float(np.max(t.d_mm[t.ends]))


def normalization_ablation(cfg: DictConfig, wires: list[str], cards: dict[str, WireCard]) -> dict:
    """Per variant and wire: nearest-neighbour transfer error from the other wires (leave one wire out)."""
    out = {}
    for variant in VARIANTS:
        data = {w: load_wire_split(processed_dir(cfg, w), cards[w], "train", variant) for w in wires}
        out[variant] = {w: nearest_neighbour_transfer(data, [o for o in wires if o != w], w) for w in wires}
    return out


# --------------------------------------------------------------------------------------------- the stage
def shared_dir(cfg: DictConfig) -> Path:
    return Path(cfg.paths.models) / "calibrate" / "shared" / str(cfg.calibrate.model)


def training_wires(c: DictConfig) -> list[str]:
    """The shared model's training wires: the scored ``shared_wires``, then the ``extra_training_wires``."""
    return list(dict.fromkeys([*c.shared_wires, *c.extra_training_wires]))


def held_out_wires(c: DictConfig) -> list[str]:
    """Every wire the shared model must never see: the validation wires, then the blind-test wires."""
    return list(dict.fromkeys([*c.validation_wires, *c.blind_wires]))


def wire_role(c: DictConfig, wire: str) -> str:
    """``training`` (a scored training wire), ``validation`` (held out; design choices have looked at it) or
    ``blind`` (held out; chosen before any run scored it, no choice looked at it)."""
    overlap = set(c.validation_wires) & set(c.blind_wires)
    if overlap:
        raise ConfigError(f"calibrate: wire(s) {', '.join(sorted(overlap))} in both calibrate.validation_wires and "
                          "calibrate.blind_wires: a wire is one or the other")
    return "blind" if wire in c.blind_wires else "validation" if wire in c.validation_wires else "training"


def check_config(cfg: DictConfig) -> tuple[list[str], list[str]]:
    """The shared model's training wires and the held-out (validation and blind) wires, checked: no held-out
    wire among the former, no wire in both held-out groups."""
    c = cfg.calibrate
    training, held = training_wires(c), held_out_wires(c)
    check_held_out(training, held)
    for w in held:
        wire_role(c, w)
    for w in training + held:
        check_wire_known(cfg, w)
    if str(c.normalization) not in VARIANTS:
        raise ConfigError(f"calibrate.normalization must be one of {', '.join(VARIANTS)}, got {c.normalization!r}")
    return training, held


def ensure_shared(cfg: DictConfig, shared: list[str], held: list[str], cards: dict[str, WireCard]):
    """The shared model: trained here unless one trained on the same wires and variant exists (reuse_shared)."""
    out = shared_dir(cfg)
    c = cfg.calibrate
    if c.reuse_shared and (out / "shared_card.json").exists():
        net, card = load_shared(out)
        if card["training_wires"] == sorted(shared) and card["variant"] == str(c.normalization):
            return net, card
    torch.set_num_threads(int(cfg.train.num_threads))
    t = OmegaConf.merge(cfg.train, c.shared_train, {"progress_bar": False})
    arch = ArchSpec.from_config(cfg.models[str(c.model)])
    train = [load_wire_split(processed_dir(cfg, w), cards[w], "train", str(c.normalization)) for w in shared]
    val = [load_wire_split(processed_dir(cfg, w), cards[w], "val", str(c.normalization)) for w in shared]
    return train_shared(train, val, arch, t, out, held, load_spec(processed_dir(cfg, shared[0])), str(c.normalization))


def _train_reference(overrides: list[str]) -> dict:
    from smasense.nets.train import train_one

    torch.set_num_threads(1)
    return train_one(compose_config("train", overrides))


def references(cfg: DictConfig, wires: list[str]) -> tuple[dict[str, Path], list[list[str]]]:
    """Each wire's full-data NN10: the pipeline's (models/<wire>/nn10: crosswire's, the same model on the same
    data) if present, else trained here; returns the model directories and the trainings still to run
    (``_train_reference`` overrides)."""
    model = str(cfg.calibrate.model)
    models = Path(cfg.paths.models)
    found = {w: models / w / model for w in wires if (models / w / model / "model_card.json").exists()}
    here = models / "calibrate" / "reference"
    todo = [w for w in wires if w not in found and not (here / w / model / "model_card.json").exists()]
    common = [f"model={model}", f"profile={cfg.profile.name}", "train.progress_bar=false",
              f"paths.params_file={cfg.paths.params_file or 'null'}", f"paths.processed={cfg.paths.processed}",
              f"paths.models={here}", "tracking.experiment=calibrate",
              *(["tracking.enabled=false"] if not cfg.tracking.get("enabled", True) else [])]
    return {w: found.get(w, here / w / model) for w in wires}, [[f"wire={w}", *common] for w in todo]


def _shared_job(cfg: DictConfig, shared: list[str], held: list[str], cards: dict[str, WireCard]) -> None:
    """The shared model's training as a joblib job (one core, beside the reference trainings)."""
    ensure_shared(cfg, shared, held, cards)


def reference_test_rmse_mm(model_dir: Path, processed: Path) -> float:
    from smasense.features.dataset import WindowDataset
    from smasense.nets.train import predict

    net, card = load_net(model_dir)
    norm = Normalization.from_dict(card["normalization"])
    ds = WindowDataset.from_processed(processed, "test", tuple(card["architecture"]["inputs"]), normalization=norm)
    return rmse(predict(net, ds), ds.target.numpy()[ds.ends.numpy()])


def score(net, calib: Calibration | None, test: WireSplit, norm: Normalization) -> float:
    return rmse(predict_mm(net, calib, test, norm), test.d_mm[test.ends])


def scoring_subset(test: WireSplit, stride: int) -> WireSplit:
    """Every ``stride``-th test window (neighbours are nearly identical): the learning curve's many scorings."""
    return WireSplit(test.wire, test.x, test.strain, test.d_mm, test.ends[::stride], test.window, test.constants,
                     test.D_scale_mm)


def calibrate_on(net, norm: Normalization, rec: WireSplit, c: DictConfig) -> Calibration:
    f = c.few_shot
    stride = max(1, len(rec.ends) // int(f.max_windows))
    sub = WireSplit(rec.wire, rec.x, rec.strain, rec.d_mm, rec.ends[::stride], rec.window, rec.constants,
                    rec.D_scale_mm)
    return fit_calibration(net, pooled_dataset([sub], norm), int(f.steps), float(f.lr), float(f.prior),
                           [float(r) for r in f.ridge_strengths], int(f.ridge_folds))


def scratch_rmse_mm(cfg: DictConfig, part: WireSplit, val: WireSplit, test: WireSplit) -> float:
    """Test RMSE [mm] of the reference a lab without the shared model has: the per-wire network
    (``calibrate.model``) trained from scratch on the same seconds of the calibration excitation, in the same
    normalized units with its own standardization, early-stopped on the wire's validation log
    (``calibrate.scratch_train``, as crosswire's few-shot scratch model)."""
    import tempfile

    from smasense.nets.module import SelfSensingModule
    from smasense.nets.train import fit

    arch = ArchSpec.from_config(cfg.models[str(cfg.calibrate.model)])
    t = OmegaConf.merge(cfg.train, cfg.calibrate.scratch_train, {"progress_bar": False})
    norm = fit_shared_normalization([part])
    train_ds = pooled_dataset([part], norm)
    torch.manual_seed(int(t.seed))
    module = SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=float(train_ds.target.mean()))
    with tempfile.TemporaryDirectory() as tmp:
        fit(module, train_ds, pooled_dataset([val], norm), t, Path(tmp))
    return score(module.net.eval(), None, test, norm)


def learning_curve(cfg: DictConfig, wire: str, net, norm: Normalization, card: WireCard, reference_mm: float) -> dict:
    c = cfg.calibrate
    d = processed_dir(cfg, wire)
    spec = load_spec(d)
    test = scoring_subset(load_wire_split(d, card, "test", str(c.normalization)), int(c.score_stride))
    random_log = load_wire_split(d, card, "train", str(c.normalization))
    longest = max(float(s) for s in c.curve_seconds)
    recording = record_calibration(cfg, wire, longest, spec, card)
    stroke = float(np.max(test.d_mm[test.ends]))
    val = scoring_subset(load_wire_split(d, card, "val", str(c.normalization)), int(c.score_stride))
    compared = OmegaConf.merge(c, {"few_shot": c.compared_few_shot.few_shot})   # the other method, same recording
    rows = []
    for seconds in [float(s) for s in c.curve_seconds]:
        row = {"seconds": seconds}
        if seconds in [float(s) for s in c.scratch_seconds]:
            row["scratch_rmse_mm"] = scratch_rmse_mm(cfg, recording.first_seconds(seconds, spec["sample_rate_Hz"]),
                                                     val, test)
        for name, source in (("calibration_excitation", recording), ("random_log", random_log)):
            part = source.first_seconds(seconds, spec["sample_rate_Hz"])
            strain = part.strain[part.ends]
            row[f"{name}_strain_range_pct"] = float(np.ptp(strain)) if len(strain) else 0.0
            calib = calibrate_on(net, norm, part, c)
            row[f"{name}_rmse_mm"] = score(net, calib, test, norm)
            # None: the cross-validation kept the shared output neuron (few-shot = zero-shot if nothing else is fitted)
            row[f"{name}_output_ridge_strength"] = calib.output_refit["strength"] if calib.output_refit else None
            row[f"{name}_baselines_rmse_mm"] = baseline_rmse_mm(part, test)
        row["compared_method_rmse_mm"] = score(net, calibrate_on(net, norm, recording.first_seconds(
            seconds, spec["sample_rate_Hz"]), compared), test, norm)
        rows.append(row)
        log.info("%s, %g s: few-shot %.4f mm (calibration excitation), %.4f mm (random log), %.4f mm (%s)", wire,
                 seconds, row["calibration_excitation_rmse_mm"], row["random_log_rmse_mm"],
                 row["compared_method_rmse_mm"], c.compared_few_shot.label)
    zero = score(net, None, test, norm)
    return {"wire": wire, "held_out": wire in held_out_wires(c), "role": wire_role(c, wire), "stroke_mm": stroke, "zero_shot_rmse_mm": zero,
            "zero_shot_pct_of_stroke": 100.0 * zero / stroke, "reference_rmse_mm": reference_mm,
            "constants_test_runs": [k.to_dict() for k in test.constants], "curve": rows}


def test_logs(interim_wire: Path) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    logs = []
    for run in sorted(Path(interim_wire).glob("*.parquet")):
        table, run_card = read_interim(run)
        if run_card["split"] == "test":
            logs.append(tuple(table.column(k).to_numpy() for k in ("v_V", "i_mA", "segment")))
    return logs


EXPORT_BASELINE_NAME = CALIBRATED_EXPORT  # in baselines.required: a calibrated export that fails stops the stage


def export_failed_fit_message(wire: str, seconds: float, rmse_mm: float, base: dict, b) -> str:
    return curve_failed_fit_message(f"calibrated export of {wire} ({seconds:g} s few-shot)", rmse_mm, base, b)


def calibrate_wire(cfg: DictConfig, wire: str, seconds: float, net=None, shared_card: dict | None = None,
                   shared_onnx: Path | None = None, stop_on_failed_fit: bool = True) -> dict:
    """One wire's calibration (``seconds`` of laser data of the calibration excitation; 0: zero-shot) and
    its calibrated export to ``models/calibrate/exports/<wire>/`` (``shared_onnx``: the shared model's ONNX
    file, exported once for every wire; None: exported here). A few-shot calibration is judged beside the
    baselines fitted on the same seconds; where it fails and ``calibrated_export`` is in ``baselines.required``,
    nothing is exported: a :class:`FailedFitError` (``stop_on_failed_fit``), or (the stage, which stops after its
    reports) the scores with ``not_exported``. Not required, it is exported with a warning."""
    from smasense.export.calibrated import export_calibrated
    from smasense.export.stage import test_windows
    from smasense.features.windows import WindowSpec

    c = cfg.calibrate
    check_wire_known(cfg, wire)
    interim = Path(cfg.paths.interim) / wire
    card = wire_card(cfg, wire, run_card_ambient_C(interim))
    if net is None:
        net, shared_card = load_shared(shared_dir(cfg))
    norm = Normalization.from_dict(shared_card["normalization"])
    d = processed_dir(cfg, wire)
    spec = load_spec(d)
    seconds = float(seconds)
    if seconds > 0:
        if seconds < float(c.min_seconds):
            raise SmasenseError(f"calibrate: {seconds:g} s of laser data is too little; at least "
                                f"calibrate.min_seconds = {c.min_seconds:g} s (one heating and one cooling)")
        rec = record_calibration(cfg, wire, seconds, spec, card)
        check_recording(rec, seconds, c)
        calib = calibrate_on(net, norm, rec, c)
        constants = rec.constants[0]
        mode = f"few-shot {seconds:g} s"
    elif seconds == 0:
        calib = Calibration.identity(net.spec)
        constants = None
        mode = "zero-shot"
    else:
        raise SmasenseError(f"calibrate: seconds must be >= 0 (0: zero-shot), got {seconds:g}")
    test = load_wire_split(d, card, "test", str(c.normalization))
    constants = constants or test.constants[0]   # zero-shot: the cold-resistance reading of the run
    rmse_mm = score(net, calib, test, norm)
    pct_of_stroke = 100 * rmse_mm / float(np.max(test.d_mm[test.ends]))
    judged = {}
    if seconds > 0:  # zero-shot has no laser data to fit a baseline on: its figure stands alone
        base = baseline_rmse_mm(rec, test)
        judged = {"baselines_rmse_mm": base, "verdict": few_shot_verdict(rmse_mm, base, cfg.baselines)}
        if not judged["verdict"]["passed"]:
            message = export_failed_fit_message(wire, seconds, rmse_mm, base, cfg.baselines)
            if EXPORT_BASELINE_NAME in set(cfg.baselines.required):   # nothing is exported: stop, or say so
                if stop_on_failed_fit:
                    raise FailedFitError(message)
                log.warning("%s: not exported", message)
                return {"test_rmse_mm": rmse_mm, "test_rmse_pct_of_stroke": pct_of_stroke, "not_exported": message,
                        **judged}
            log.warning("%s (exported: %s is not in baselines.required)", message, EXPORT_BASELINE_NAME)
    window = WindowSpec(shared_card["window"]["n_samples"], shared_card["window"]["lag_samples"])
    out_dir = Path(cfg.paths.models) / "calibrate" / "exports" / wire
    result = export_calibrated(net, shared_card, wire, constants, calib,
                               test_windows(d, list(net.spec.inputs), window), test_logs(interim), out_dir,
                               OmegaConf.to_container(cfg.export.tolerance_mm),
                               extra={"mode": mode, "seconds": seconds, "held_out": wire in held_out_wires(c),
                                      "role": wire_role(c, wire),
                                      "test_rmse_mm": rmse_mm,
                                      "test_rmse_pct_of_stroke": pct_of_stroke, **judged},
                               shared_onnx=shared_onnx)
    log.info("%s: %s calibration, test RMSE %.4f mm; export in %s", wire, mode, rmse_mm, out_dir)
    return result


def parity_log(cfg: DictConfig, wire: str, R_cold_ohm: float, shared_card: dict, seconds: float = 30.0):
    """A synthetic electrical log for the parity checks of an export without laser data: the calibration
    excitation's current over the wire's characterization range, and v = i R with R swept 0-10 % above the
    cold-resistance reading with the current (a heating wire's range). It checks that the ONNX, C and Python
    implementations agree on the wire's inputs, not what the wire would measure. Returns the physical-unit
    windows and the raw ``(v_V, i_mA, segment)`` run."""
    from smasense.features.preprocess import features_from_signals
    from smasense.features.windows import WindowSpec, gather, valid_window_ends
    from smasense.rig.params import wire_from_config

    wire_p = wire_from_config(cfg.wires[wire])
    low, high = wire_p.char_current_min_mA, wire_p.char_current_max_mA
    rate_Hz = float(shared_card["sample_rate_Hz"])
    i = calibration_current(seconds, rate_Hz, np.random.default_rng(0), low=low, high=high,
                            frequency_min_Hz=wire_p.char_frequency_min_Hz, frequency_max_Hz=wire_p.char_frequency_max_Hz)
    v = 1e-3 * i * R_cold_ohm * (1.0 + 0.1 * (i - low) / (high - low))
    segment = np.zeros(len(i), np.int32)
    settings = FeatureSettings.from_config(OmegaConf.create({
        "sample_rate_Hz": rate_Hz, "window": shared_card["window"], "low_current": shared_card["low_current"],
        "filter": {k: shared_card["filter"][k] for k in ("window_samples", "sigma_samples")}}))
    feats = features_from_signals(v, i, segment, settings)
    x = np.stack([feats[k] for k in shared_card["architecture"]["inputs"]], axis=1)
    window = WindowSpec(shared_card["window"]["n_samples"], shared_card["window"]["lag_samples"])
    ends = valid_window_ends(segment, np.all(np.isfinite(x), axis=1), window,
                             warmup_samples=settings.filter_window_samples)
    return gather(x, ends, window).astype(np.float32), [(v, i, segment)]


# A cold reading this far from the material's cold resistance over the wire's geometry is refused: the data
# sheets' ohm/m and the simulator's resistivity differ by up to 1.6x (docs/simulator_card_held_out_wires.md,
# "Resistance"), a reading in kohm or mohm by 1000x.
COLD_READING_MAX_FACTOR = 3.0


def nominal_cold_resistance_ohm(cfg: DictConfig, wire: str, ambient_C: float) -> float:
    """The wire's cold resistance from its material and geometry (martensite at ambient, rho L / A) [ohm]."""
    from smasense.rig.params import wire_from_config

    w = wire_from_config(cfg.wires[wire], ambient_C=ambient_C)
    return w.resistivity_ohm_m(1.0, ambient_C) * w.length_austenite_m / (np.pi * w.diameter_m ** 2 / 4.0)


def check_cold_reading(cfg: DictConfig, wire: str, R_cold_ohm: float, ambient_C: float) -> None:
    """Refuse a cold-resistance reading that cannot be this wire's (wrong units, wrong wire, an open lead)."""
    nominal = nominal_cold_resistance_ohm(cfg, wire, ambient_C)
    if not nominal / COLD_READING_MAX_FACTOR <= R_cold_ohm <= nominal * COLD_READING_MAX_FACTOR:
        raise SmasenseError(
            f"calibrate {wire}: R_cold_ohm = {R_cold_ohm:g} ohm is {R_cold_ohm / nominal:.3g}x the {nominal:.4g} ohm "
            f"its material and geometry give (accepted: 1/{COLD_READING_MAX_FACTOR:g}x to {COLD_READING_MAX_FACTOR:g}x): "
            "a reading in ohm of this wire, cold, carrying only a small sensing current?")


def number_option(cfg: DictConfig, key: str) -> float | None:
    """``cfg.<key>`` as a float (None if unset), or a ConfigError naming the key."""
    value = cfg.get(key)
    if value is None:
        return None
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"calibrate: {key}={value!r} is not a number") from None


def zero_shot_from_reading(cfg: DictConfig, wire: str, R_cold_ohm: float, ambient_C: float | None = None) -> dict:
    """Zero-shot export of a wire with no laser data and no processed logs: its run card (conf/wire/<wire>.yaml)
    and one cold-resistance reading. Written UNSCORED (no test split: ``test_rmse_mm`` is None); the parity
    checks run on :func:`parity_log`."""
    from smasense.export.calibrated import export_calibrated

    check_wire_known(cfg, wire)
    if not np.isfinite(R_cold_ohm) or R_cold_ohm <= 0:
        raise SmasenseError(f"calibrate {wire}: R_cold_ohm = {R_cold_ohm!r} is not a positive cold-resistance reading")
    ambient_C = float(cfg.rig.ambient.temperature_C if ambient_C is None else ambient_C)
    if not -40.0 <= ambient_C <= 80.0:
        raise SmasenseError(f"calibrate {wire}: ambient_C = {ambient_C:g} C is no lab's ambient (-40 to 80 C)")
    check_cold_reading(cfg, wire, float(R_cold_ohm), ambient_C)
    card = wire_card(cfg, wire, ambient_C)
    constants = WireConstants.laser_free(card, float(R_cold_ohm)).for_variant(str(cfg.calibrate.normalization))
    net, shared_card = load_shared(shared_dir(cfg))
    windows, logs = parity_log(cfg, wire, float(R_cold_ohm), shared_card)
    out_dir = Path(cfg.paths.models) / "calibrate" / "exports" / wire
    result = export_calibrated(net, shared_card, wire, constants, Calibration.identity(net.spec), windows, logs,
                               out_dir, OmegaConf.to_container(cfg.export.tolerance_mm),
                               extra={"mode": "zero-shot, unscored (no laser data)", "seconds": 0.0, "scored": False,
                                      "held_out": wire in held_out_wires(cfg.calibrate),
                                      "role": wire_role(cfg.calibrate, wire), "test_rmse_mm": None,
                                      "test_rmse_pct_of_stroke": None, "ambient_C": ambient_C,
                                      "parity_inputs": "synthetic electrical log (parity_log): implementations "
                                                       "agree; no accuracy figure"})
    log.warning("%s: zero-shot export from R_cold = %g ohm at %g C ambient, UNSCORED (no laser data); export in %s",
                wire, R_cold_ohm, ambient_C, out_dir)
    return result


def _wire_job(cfg: DictConfig, wire: str, card: WireCard, reference: str, shared_onnx: Path) -> tuple[dict, dict]:
    """One wire's learning curve and calibrated export (a joblib job: one core)."""
    torch.set_num_threads(1)
    net, shared_card = load_shared(shared_dir(cfg))
    norm = Normalization.from_dict(shared_card["normalization"])
    curve = learning_curve(cfg, wire, net, norm, card, reference_test_rmse_mm(Path(reference), processed_dir(cfg, wire)))
    curve["reference_model"] = reference
    export = calibrate_wire(cfg, wire, float(cfg.calibrate.export_seconds), net, shared_card, shared_onnx,
                            stop_on_failed_fit=False)   # the stage stops after its reports
    keep = ("test_rmse_mm", "test_rmse_pct_of_stroke", "checks", "c_stream_vs_python_max_abs_mm",
            "c_net_vs_onnxruntime_max_abs_mm", "c_wire_set_vs_onnxruntime_max_abs_mm", "onnx_vs_torch_max_abs_mm",
            "baselines_rmse_mm", "verdict", "not_exported")
    return curve, {k: export[k] for k in keep if k in export}


def _call(fn, *args):
    """``fn(*args)``: lets one ``map_jobs`` run the shared training beside the reference trainings."""
    return fn(*args)


def run_stage(cfg: DictConfig) -> dict:
    from smasense.export.calibrated import export_shared_onnx
    from smasense.nets import calibrate_report
    from smasense.tracking.mlflow_utils import log_processed_datasets, stage_run

    c = cfg.calibrate
    if cfg.get("wire"):
        R_cold_ohm, ambient_C = number_option(cfg, "R_cold_ohm"), number_option(cfg, "ambient_C")
        if R_cold_ohm is not None:   # a new wire: its run card and a cold-resistance reading only
            if float(cfg.seconds) != 0:
                raise ConfigError(f"calibrate: R_cold_ohm= calibrates zero-shot (seconds=0), got seconds={cfg.seconds}; "
                                  "few-shot needs the wire's logs (data/processed and data/interim)")
            return zero_shot_from_reading(cfg, str(cfg.wire.name), R_cold_ohm, ambient_C)
        return calibrate_wire(cfg, str(cfg.wire.name), float(cfg.seconds))
    shared, held = check_config(cfg)
    wires = list(c.shared_wires) + held   # scored per wire; the extra training wires only train the shared model
    cards = {w: wire_card(cfg, w, run_card_ambient_C(Path(cfg.paths.interim) / w)) for w in shared + held}
    # Every training is independent of the others: the shared model beside the references, one core each.
    timer = time.perf_counter()
    refs, to_train = references(cfg, wires)
    map_jobs(_call, [(_shared_job, cfg, shared, held, cards), *((_train_reference, o) for o in to_train)],
             int(c.n_jobs), progress="calibrate: shared and reference trainings")
    net, shared_card = load_shared(shared_dir(cfg))
    stage_s = {"shared and reference trainings": time.perf_counter() - timer}
    result: dict = {"shared_wires": list(c.shared_wires), "extra_training_wires": list(c.extra_training_wires),
                    "held_out": held, "validation_wires": list(c.validation_wires), "blind_wires": list(c.blind_wires),
                    "model": str(c.model),
                    "normalization": str(c.normalization), "shared_training": shared_card["training"],
                    "curve_seconds": [float(s) for s in c.curve_seconds], "export_seconds": float(c.export_seconds),
                    "compared_method": str(c.compared_few_shot.label),
                    "wires": {}}
    timer = time.perf_counter()
    shared_onnx = export_shared_onnx(net, shared_card, shared_dir(cfg) / "model.onnx")   # one file for every wire
    jobs = map_jobs(_wire_job, [(cfg, w, cards[w], str(refs[w]), shared_onnx) for w in wires], int(c.n_jobs),
                    progress="calibrate: learning curves and exports")
    stage_s["learning curves and exports"] = time.perf_counter() - timer
    for w, (curve, export) in zip(wires, jobs):
        result["wires"][w] = curve
    timer = time.perf_counter()
    result["normalization_ablation_pct_of_stroke"] = normalization_ablation(cfg, wires, cards)
    result["exports"] = {w: export for w, (_, export) in zip(wires, jobs)}
    exported = [w for w in wires if "not_exported" not in result["exports"][w]]
    result["embedded_cost"] = (calibrate_report.embedded_cost(cfg, net, shared_card, exported[0]) if exported
                               else {"available": False, "reason": "no wire exported (every export a failed fit)"})
    reports = Path(cfg.paths.reports)
    result["figures"] = calibrate_report.figures(cfg, result, cards, reports / "figures" / "calibrate")
    stage_s["ablation, embedded cost, figures"] = time.perf_counter() - timer
    result["stage_seconds"] = stage_s
    failed = calibrate_report.add_verdicts(result, cfg.baselines) + reference_failed_fits(cfg, result)
    result["failed_fits"] = [msg for _, msg in failed]
    result["targets"] = calibrate_report.targets(result, c.targets)
    atomic_write_bytes(reports / "calibrate.json", json.dumps(result, indent=2).encode())
    atomic_write_bytes(reports / "calibrate.md", calibrate_report.markdown(result).encode())
    with stage_run(cfg.tracking, run_name="calibrate", params=stage_params(cfg),
                   tags={"stage": "calibrate", "wire": ",".join(wires), "architecture": str(c.model)}) as mlf:
        for w in shared:   # the shared model has no run of its own: what it learned from, on the stage's run
            log_processed_datasets(mlf, processed_dir(cfg, w), f"{w}-shared-{c.model}")
        if mlf:
            for w, r in result["wires"].items():
                mlf.log_metrics({f"{w}.zero_shot_rmse_mm": r["zero_shot_rmse_mm"], f"{w}.reference_rmse_mm":
                                 r["reference_rmse_mm"], **{f"{w}.few_shot_{row['seconds']:g}s_rmse_mm":
                                                            row["calibration_excitation_rmse_mm"] for row in r["curve"]}})
            mlf.log_artifact(str(reports / "calibrate.md"))
            mlf.log_artifact(str(reports / "calibrate.json"))
    for _, msg in failed:
        log.warning("%s", msg)
    gated = [msg for name, msg in failed if name in set(cfg.baselines.required)]
    if gated:  # after the reports: they show why
        raise FailedFitError("; ".join(gated) + f" (see {reports / 'calibrate.md'})")
    return result


def reference_failed_fits(cfg: DictConfig, result: dict) -> list[tuple[str, str]]:
    """Each wire's reference (its per-wire NN10 on the full data, the targets' denominator) judged beside the
    baselines on its own training split (``judged.wire_baselines``), recorded in ``result["wires"][w]``."""
    from smasense.nets import baselines as bl
    from smasense.nets.judged import wire_baselines
    from smasense.nets.train import load_net

    out = []
    for w, r in result["wires"].items():
        model_dir = Path(r["reference_model"])
        net, card = load_net(model_dir)
        judged = wire_baselines(processed_dir(cfg, w), model_dir, net, card, cfg.baselines)
        r["reference_verdict"] = {**judged["verdict"], "judged_on": judged["judged_on"],
                                  "judged_rmse_mm": judged["judged_rmse_mm"],
                                  "baselines_rmse_mm": {k: v[judged["judged_on"]]
                                                        for k, v in judged["baselines_rmse_mm"].items()}}
        if not judged["verdict"]["passed"]:
            out.append((f"{result['model']}_reference", bl.failed_fit_message(
                f"reference {result['model']} on {w}", judged["judged_rmse_mm"],
                r["reference_verdict"]["baselines_rmse_mm"], float(cfg.baselines.min_improvement),
                judged["judged_on"])))
    return out
