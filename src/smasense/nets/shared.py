"""One self-sensing network for every wire: trained on several wires in wire-normalized units.

- :func:`load_wire_split`: a wire's processed split in normalized units (r = R/R_cold, p = P/P_scale,
  target strain in %), with the per-run constants measured without the laser;
- :func:`train_shared`: NN10's architecture on the pooled training wires (never a held-out one);
- :class:`Calibration`: the per-wire constants a calibration may adjust besides R_cold, P_scale and D_scale:
  an affine map of each standardized input, a shift of every H1 bias and the output neuron's own weights
  and bias (on the last hidden layer). Zero-shot is the identity; few-shot (:func:`fit_calibration`) fits
  the input and H1 constants by gradient descent, then the output layer in closed form (ridge regression on
  the frozen hidden features, its strength by blocked cross-validation on the calibration data), with the
  shared weights frozen, so one network (one binary) serves every calibrated wire.
"""

from __future__ import annotations

import copy
import json
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from torch import nn
from torch.func import functional_call

from smasense.errors import ConfigError, SmasenseError
from smasense.features.dataset import WindowDataset
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FEATURES, load_spec
from smasense.features.windows import WindowSpec
from smasense.features.wire_normalization import WireCard, WireConstants, cold_resistance_ohm
from smasense.util.io import atomic_write_bytes
from smasense.nets.architectures import ArchSpec, SelfSensingNet

log = logging.getLogger(__name__)
SHARED_CARD = "shared_card.json"
RIDGE_ACTIVE_SET_ITERATIONS = 10   # the ReLU's active set settles in 2-4 in practice


@dataclass
class WireSplit:
    """One wire's split in normalized units; ``ends`` index its own arrays."""

    wire: str
    x: np.ndarray            # (N, 2): r, p (or the units of the chosen variant)
    strain: np.ndarray       # (N,): target in the variant's unit (% strain for the full normalization)
    d_mm: np.ndarray         # (N,): the laser, only to score
    ends: np.ndarray
    window: WindowSpec
    constants: list[WireConstants]   # per run (each run has its own cold-resistance reading)
    D_scale_mm: float

    def first_seconds(self, seconds: float, sample_rate_Hz: float) -> "WireSplit":
        """The windows ending within the first ``seconds`` of the split (its first run)."""
        n = int(round(seconds * sample_rate_Hz))
        return WireSplit(self.wire, self.x, self.strain, self.d_mm, self.ends[self.ends < n], self.window,
                         self.constants, self.D_scale_mm)


def run_constants(v_V: np.ndarray, i_mA: np.ndarray, card: WireCard, sample_rate_Hz: float,
                  threshold_mA: float, variant: str, where: str) -> WireConstants:
    """A run's constants from its electrical signals and the wire card: never from the laser."""
    return WireConstants.laser_free(card, cold_resistance_ohm(v_V, i_mA, sample_rate_Hz, threshold_mA, where)) \
        .for_variant(variant)


def normalized_split(table: dict[str, np.ndarray], card: WireCard, spec: dict, variant: str,
                     where: str) -> WireSplit:
    """Per-sample columns (``run_id, v_V, i_mA, R_ohm, P_W, d_mm, window_end``) to a :class:`WireSplit`."""
    run = np.asarray(table["run_id"])
    starts = np.flatnonzero(np.r_[True, run[1:] != run[:-1]])
    stops = np.r_[starts[1:], len(run)]
    x = np.empty((len(run), 2))
    constants = []
    for a, b in zip(starts, stops):
        c = run_constants(table["v_V"][a:b], table["i_mA"][a:b], card, spec["sample_rate_Hz"],
                          spec["low_current"]["threshold_mA"], variant, f"{where} run {run[a]}")
        x[a:b] = c.inputs(table["R_ohm"][a:b], table["P_W"][a:b])
        constants.append(c)
    D_scale = constants[0].D_scale_mm
    window = WindowSpec(spec["window"]["n_samples"], spec["window"]["lag_samples"])
    return WireSplit(card.name, x, np.asarray(table["d_mm"]) / D_scale, np.asarray(table["d_mm"]),
                     np.flatnonzero(table["window_end"]), window, constants, D_scale)


def load_wire_split(processed_wire: Path, card: WireCard, split: str, variant: str = "R+P+D") -> WireSplit:
    """``data/processed/<wire>/<split>.parquet`` in wire-normalized units."""
    spec = load_spec(processed_wire)
    path = Path(processed_wire) / f"{split}.parquet"
    if not path.exists():
        raise SmasenseError(f"{path}: no {split} split for wire {card.name}")
    t = pq.read_table(path, columns=["run_id", "v_V", "i_mA", *FEATURES, "d_mm", "window_end"])
    cols = {c: t.column(c).to_numpy() for c in t.column_names if c != "run_id"}
    runs = t.column("run_id").combine_chunks().dictionary_encode()   # to_pylist of 1.2 M strings takes seconds
    cols["run_id"] = np.asarray(runs.dictionary.to_pylist(), dtype=object)[runs.indices.to_numpy()]
    return normalized_split(cols, card, spec, variant, str(path))


def pooled_dataset(splits: list[WireSplit], norm: Normalization) -> WindowDataset:
    """All wires' windows in one dataset (each window stays inside its wire's arrays)."""
    offsets = np.cumsum([0, *[len(s.x) for s in splits[:-1]]])
    return WindowDataset(norm.apply(np.concatenate([s.x for s in splits])).astype(np.float32),
                         np.concatenate([s.strain for s in splits]),
                         np.concatenate([s.ends + o for s, o in zip(splits, offsets)]), splits[0].window)


def fit_shared_normalization(splits: list[WireSplit], held_out: list[str] = ()) -> Normalization:
    """Standardization of the normalized inputs, pooled over the training wires (fixed for every wire): never
    from a ``held_out`` wire's data (checked)."""
    check_held_out([s.wire for s in splits], list(held_out))
    return Normalization.fit(FEATURES, [np.concatenate([s.x[:, k] for s in splits]) for k in range(len(FEATURES))])


TRAINING_WIRES = "training wires (calibrate.shared_wires, calibrate.extra_training_wires)"


def check_held_out(training_wires: list[str], held_out: list[str], what: str = TRAINING_WIRES) -> None:
    """A held-out wire must never reach the shared model's training (``what``: the wires' role, for the error)."""
    leak = sorted(set(training_wires) & set(held_out))
    if leak:
        raise ConfigError(f"the shared model's {what} "
                          f"contain held-out wire(s) {', '.join(leak)} (calibrate.validation_wires, "
                          "calibrate.blind_wires): it must never see them")


class Calibration(nn.Module):
    """The per-wire constants of the shared network besides R_cold, P_scale and D_scale.

    The output neuron of a calibrated wire is relu(g ((W + dW) h + b) + c): ``output_weight`` (dW) is the
    wire's change of the shared output weights, ``output_gain`` (g) and ``output_offset`` (c) its affine map."""

    def __init__(self, n_inputs: int, h1_units: int, last_units: int):
        super().__init__()
        self.input_gain = nn.Parameter(torch.ones(n_inputs))
        self.input_offset = nn.Parameter(torch.zeros(n_inputs))
        self.h1_bias = nn.Parameter(torch.zeros(h1_units))
        self.output_weight = nn.Parameter(torch.zeros(last_units))
        self.output_gain = nn.Parameter(torch.ones(()))
        self.output_offset = nn.Parameter(torch.zeros(()))
        # what the closed-form output refit chose (fit_output_ridge's answer; None: not run): its strength None
        # means the cross-validation kept the shared output neuron
        self.output_refit: dict | None = None

    @classmethod
    def identity(cls, spec: ArchSpec) -> "Calibration":
        """Zero-shot: the shared network unchanged."""
        return cls(spec.n_inputs, spec.h1_units, spec.last_hidden_units)

    def deviation(self) -> torch.Tensor:
        """Squared distance from the identity (zero-shot): the prior of a few-shot fit."""
        return ((self.input_gain - 1) ** 2).sum() + (self.input_offset ** 2).sum() + (self.h1_bias ** 2).sum() \
            + (self.output_weight ** 2).sum() + (self.output_gain - 1) ** 2 + self.output_offset ** 2

    def to_dict(self) -> dict:
        return {k: v.detach().double().numpy().tolist() for k, v in self.named_parameters()}

    @classmethod
    def from_dict(cls, d: dict) -> "Calibration":
        c = cls(len(d["input_gain"]), len(d["h1_bias"]), len(d["output_weight"]))
        with torch.no_grad():
            for k, v in c.named_parameters():
                v.copy_(torch.tensor(d[k], dtype=torch.float32))
        return c


def h1_bias_name(net: SelfSensingNet) -> str:
    return "h1.input.bias" if hasattr(net.h1, "input") else "h1.linear.bias"


def calibrated_forward(net: SelfSensingNet, calib: Calibration, x: torch.Tensor) -> torch.Tensor:
    """The shared network with a wire's calibration, on standardized windows; output in the target unit.

    relu(g (W h + b) + c) = relu((g W) h + (g b + c)): the output map folds into the output layer, the H1
    shift into H1's bias, so the shared network's forward runs unchanged (no second copy of it)."""
    params = dict(net.named_parameters())
    bias = h1_bias_name(net)
    params[bias] = params[bias] + calib.h1_bias
    params["out.weight"] = (params["out.weight"] + calib.output_weight) * calib.output_gain
    params["out.bias"] = params["out.bias"] * calib.output_gain + calib.output_offset
    return functional_call(net, params, (x * calib.input_gain + calib.input_offset,))


@torch.no_grad()
def calibrated_hidden(net: SelfSensingNet, calib: Calibration, x: torch.Tensor) -> torch.Tensor:
    """The last hidden layer's output of the calibrated network (what its output neuron reads)."""
    shifted = copy.deepcopy(net)
    dict(shifted.named_parameters())[h1_bias_name(net)].add_(calib.h1_bias)
    return shifted.hidden(x * calib.input_gain + calib.input_offset)


def output_layer(net: SelfSensingNet, calib: Calibration) -> tuple[np.ndarray, float]:
    """The calibrated output neuron's weights and bias, folded: y = relu(w h + b)."""
    g = float(calib.output_gain.detach())
    w = (net.out.weight.detach().double().numpy()[0] + calib.output_weight.detach().double().numpy()) * g
    return w, float(net.out.bias.detach().double()[0]) * g + float(calib.output_offset.detach())


class PhysicalCalibratedNet(nn.Module):
    """Physical-unit windows (R [ohm], P [W]) -> D [mm] for one calibrated wire: what the export runs."""

    def __init__(self, net: SelfSensingNet, norm: Normalization, constants: WireConstants, calib: Calibration):
        super().__init__()
        self.net, self.calib = net, calib
        self.register_buffer("scale", torch.tensor([constants.R_cold_ohm, constants.P_scale_W], dtype=torch.float32))
        self.register_buffer("mean", torch.tensor(norm.mean, dtype=torch.float32))
        self.register_buffer("std", torch.tensor(norm.std, dtype=torch.float32))
        self.D_scale_mm = float(constants.D_scale_mm)

    def forward(self, window: torch.Tensor) -> torch.Tensor:
        return calibrated_forward(self.net, self.calib, (window / self.scale - self.mean) / self.std) * self.D_scale_mm


def fit_calibration(net: SelfSensingNet, ds: WindowDataset, steps: int, lr: float, prior: float,
                    ridge_strengths: list[float] = (), ridge_folds: int = 5, stride: int = 5,
                    seed: int = 0) -> Calibration:
    """Few-shot: the calibration constants fitted on ``ds`` with the shared weights frozen: the input affine
    map, H1's bias shift and the output's affine map by full-batch Adam, then (``ridge_strengths``) the output
    neuron's weights and bias in closed form on the hidden features (:func:`fit_output_ridge`)."""
    torch.manual_seed(seed)
    net = net.eval()
    for p in net.parameters():
        p.requires_grad_(False)
    calib = Calibration.identity(net.spec)
    calib.output_weight.requires_grad_(False)   # the closed-form step's: a gradient fit of it overfits
    x, y = ds[torch.arange(0, len(ds), stride)]   # neighbouring windows are nearly identical
    opt = torch.optim.Adam([p for p in calib.parameters() if p.requires_grad], lr=lr)
    for _ in range(steps):
        opt.zero_grad()
        loss = torch.mean((calibrated_forward(net, calib, x) - y) ** 2) + prior * calib.deviation()
        loss.backward()
        opt.step()
    if len(ridge_strengths):
        calib.output_refit = fit_output_ridge(net, calib, x, y, ridge_strengths, ridge_folds)
    return calib


def fit_output_ridge(net: SelfSensingNet, calib: Calibration, x: torch.Tensor, y: torch.Tensor,
                     strengths: list[float], folds: int) -> dict:
    """The output neuron refitted in closed form on the calibrated hidden features ``h`` (frozen):
    min sum (w h + b - y)^2 + lam |w - w0|^2, ridge towards the current output weights w0 (the shared ones
    after the gradient step), with lam = strength * mean(h^2) * n. The strength is chosen by blocked
    cross-validation over ``folds`` contiguous stretches of the recording (neighbouring windows are nearly
    identical: a random split would leak); keeping w0 is one of the candidates, so the refit is only taken
    where it predicts held-back seconds better. Updates ``calib`` in place; returns the CV errors."""
    h = calibrated_hidden(net, calib, x).double().numpy()
    target = y.double().numpy()
    w0, b0 = output_layer(net, calib)
    A = np.c_[h, np.ones(len(h))]
    theta0 = np.r_[w0, b0]
    penalty = np.diag(np.r_[np.ones(len(w0)), 0.0])   # the bias is free: one constant is always identifiable
    scale = float(np.mean(h ** 2)) or 1.0

    def solve(rows: np.ndarray, strength: float | None) -> np.ndarray:
        """The ridge solution of the output's ReLU loss: least squares on the windows the ReLU passes
        (a clipped window, target at or below its zero, costs nothing and must not pull the line), repeated
        until that set settles (the loss is quadratic for a fixed set)."""
        theta = theta0
        if strength is None:
            return theta
        active = None
        for _ in range(RIDGE_ACTIVE_SET_ITERATIONS):
            now = rows[A[rows] @ theta > 0.0]
            if active is not None and np.array_equal(now, active):
                break
            active = now
            Ar = A[active]
            lhs = Ar.T @ Ar + strength * scale * len(rows) * penalty
            theta = theta0 + np.linalg.lstsq(lhs, Ar.T @ (target[active] - Ar @ theta0), rcond=None)[0]
        return theta

    rows = np.arange(len(A))
    blocks = np.array_split(rows, folds)
    cv = {}
    for strength in [None, *map(float, strengths)]:
        sq = [np.sum((np.maximum(A[blk] @ solve(np.setdiff1d(rows, blk), strength), 0.0) - target[blk]) ** 2)
              for blk in blocks]
        cv[strength] = float(np.sum(sq) / len(rows))
    best = min(cv, key=cv.get)
    theta = solve(rows, best)
    with torch.no_grad():
        calib.output_gain.fill_(1.0)
        calib.output_weight.copy_(torch.from_numpy(theta[:-1] - net.out.weight.detach().double().numpy()[0]))
        calib.output_offset.fill_(float(theta[-1] - float(net.out.bias.detach().double()[0])))
    return {"strength": best, "cv_mse": {str(k): v for k, v in cv.items()}}


@torch.inference_mode()
def predict_mm(net: SelfSensingNet, calib: Calibration | None, split: WireSplit, norm: Normalization) -> np.ndarray:
    """The shared network's estimate [mm] at every window end of ``split``."""
    calib = calib or Calibration.identity(net.spec)
    ds = pooled_dataset([split], norm)
    out = [calibrated_forward(net, calib, x) for x, _ in
           torch.utils.data.DataLoader(ds, batch_size=None, sampler=torch.utils.data.BatchSampler(
               torch.utils.data.SequentialSampler(ds), 8192, drop_last=False))]
    return torch.cat(out).numpy().astype(np.float64) * split.D_scale_mm


def load_shared(model_dir: Path) -> tuple[SelfSensingNet, dict]:
    path = Path(model_dir) / SHARED_CARD
    if not path.exists():
        raise SmasenseError(f"{path}: no shared model (run `python pipelines/calibrate.py` first)")
    card = json.loads(path.read_text())
    arch = ArchSpec(**{**card["architecture"], "inputs": tuple(card["architecture"]["inputs"])})
    net = SelfSensingNet(arch)
    net.load_state_dict(torch.load(Path(model_dir) / "model.pt", weights_only=True))
    return net.eval(), card


def train_shared(train: list[WireSplit], val: list[WireSplit], arch: ArchSpec, t, out_dir: Path,
                 held_out: list[str], spec: dict, variant: str) -> tuple[SelfSensingNet, dict]:
    """NN10's architecture on the pooled training wires; writes ``model.pt`` and ``shared_card.json``."""
    from smasense.nets.module import SelfSensingModule
    from smasense.nets.train import fit

    check_held_out([s.wire for s in train], held_out)
    # early stopping picks the epoch by the val splits: a held-out wire there would select the model on it
    check_held_out([s.wire for s in val], held_out, "early-stopping wires (their validation splits)")
    torch.manual_seed(int(t.seed))
    norm = fit_shared_normalization(train, held_out)
    train_ds, val_ds = pooled_dataset(train, norm), pooled_dataset(val, norm)
    module = SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=float(train_ds.target.mean()))
    fitted = fit(module, train_ds, val_ds, t, Path(out_dir))
    net = module.net.eval()
    torch.save(net.state_dict(), Path(out_dir) / "model.pt")
    card = {"name": f"shared_{arch.name}", "variant": variant,
            "architecture": {"name": arch.name, "inputs": list(arch.inputs), "h1_units": arch.h1_units,
                             "h1_kind": arch.h1_kind, "h2_units": arch.h2_units, "h2_kind": arch.h2_kind,
                             "window_samples": arch.window_samples},
            "training_wires": sorted({s.wire for s in train}), "early_stopping_wires": sorted({s.wire for s in val}),   # their val splits
            "normalization_wires": sorted({s.wire for s in train}),
            "held_out": sorted(held_out), "normalization": norm.to_dict(),
            "window": spec["window"], "filter": spec["filter"], "low_current": spec["low_current"],
            "sample_rate_Hz": spec["sample_rate_Hz"],
            "training": {"best_epoch": fitted.best_epoch, "epochs": fitted.epochs, "fit_seconds": fitted.seconds,
                         "train_windows": len(train_ds)}}
    atomic_write_bytes(Path(out_dir) / SHARED_CARD, json.dumps(card, indent=2).encode())
    return net, card
