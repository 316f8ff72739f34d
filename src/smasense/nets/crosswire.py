"""The ``crosswire`` stage: NN10 on each wire type, a 3x3 transfer matrix, and few-shot calibration.

- NN10 trained per wire (type 1 reuses the sweep's model); train/val/test RMSE beside the paper's;
- transfer: the model trained on wire i, unchanged (its own normalization), on wire j's test data;
- few-shot: the type-1 model fine-tuned on 60 s of another wire's training log, against the same
  architecture trained from scratch on the same 60 s (both with the normalization refitted on those 60 s,
  both early-stopped on the target wire's validation data), scored on its test data;
- every model beside the training-mean constant and the linear least-squares fit on the same data
  (:mod:`smasense.nets.baselines`): failed fits are warned in the reports, and stop the stage for the models
  the pipeline uses downstream (``baselines.required``); a transfer that loses to the target wire's
  baselines is a finding in the matrix.

Why few-shot once collapsed to a constant 0 (type 2, the first 60 s): those seconds barely move the wire
(0.27 of its 1.55 mm, mean 0.014 mm), so the data teach "about 0" and the ReLU output makes it exactly 0,
with no gradient left to recover; the same happens with the full split's normalization (not the refit), and
a linear output learns a poor model instead of a dead one. ``crosswire.few_shot_slice=most_motion`` took the
60 s where the displacement spreads widest, as a calibration log would be recorded.

Why few-shot then still lost to the linear fit on the same 60 s (``scripts/crosswire_few_shot_diagnosis.py``
measures each): the widest-spread 60 s of type 3 are full strokes only, cells of (R, P, d) holding 66 % of
the log's samples; the networks fit them (0.012 mm) and fail in between (0.106 mm on validation windows inside
the slice's R, P range, the line 0.049), so ``spread`` takes the 60 s as 6 pieces evenly over the log (91 %);
a constant rate with patience 5 stopped on validation noise (kept epoch 2-3) and the 40-epoch cap stopped
type 2's scratch model, so the fits take the per-wire training's schedule and patience (``train``; at profile full a
constant rate and patience 40 since 3baf817, a plateau schedule and 12 before); and on the
spread slice a fresh network's ReLU output started negative on every window (:func:`start_alive`).
Known limit: which 60 s decides much; on five wires no rule (spread in 3, 6 or 12 pieces, covering) passes every
wire, and a ReLU output can still die during the first epoch (type 3, spread in 3 pieces).
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from joblib import Parallel, delayed
from omegaconf import DictConfig, OmegaConf

from smasense.config import FEW_SHOT_KINDS, compose_config, stage_params  # the models of a few-shot target
from smasense.errors import SmasenseError
from smasense.features.dataset import WindowDataset
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FEATURES, load_spec
from smasense.util.io import atomic_write_bytes
from smasense.nets import baselines as bl
from smasense.nets import judged
from smasense.nets.architectures import ArchSpec
from smasense.nets.module import SelfSensingModule
from smasense.nets.train import fit, load_net, rmse, train_one
from smasense.targets import PAPER_NN10_RMSE_MM as PAPER_RMSE_MM

log = logging.getLogger(__name__)


def _train_wire(overrides: list[str]) -> dict:
    torch.set_num_threads(1)
    return train_one(compose_config("train", overrides))


SLICE_PICKS = ("first", "most_motion", "coverage", "spread", "covering")
# "spread": the seconds as this many equal pieces; 6 pieces of 60 s are 10 s each, two heatings and coolings
# (one takes ~5 s: calibrate.min_seconds) and 1 s of windows lost per piece (the window spans 0.9 s)
SPREAD_PIECES = 6
COVERAGE_BINS = 10  # cells per signal for "coverage": a tenth of each signal's range, chosen before any fit


def slice_start(d_mm: np.ndarray, n: int, pick: str, step: int, inputs: np.ndarray | None = None) -> int:
    """Where the few-shot slice of ``n`` samples starts in the training log (starts every ``step`` samples).

    *first*: at the start. *most_motion*: where the displacement spreads widest (largest standard deviation
    over the slice): type 2's first 60 s span 0.27 of its 1.55 mm. *coverage*: where the slice visits most of
    the log's operating states (:func:`coverage_scores`, on ``inputs`` (samples x signals, e.g. R and P) and the
    displacement): the widest spread is full strokes only, two clusters of states, and a network fitted on
    them fails between them (type 3: the most_motion slice visits cells holding 66 % of the log's samples, the
    coverage slice 94 %; ``scripts/crosswire_few_shot_diagnosis.py``).
    """
    if pick not in SLICE_PICKS or pick == "spread":
        raise SmasenseError(f"crosswire.few_shot_slice must be one of {', '.join(SLICE_PICKS[:-1])} for one "
                            f"piece, got {pick!r}")
    if pick == "first" or len(d_mm) <= n:
        return 0
    d = np.nan_to_num(np.asarray(d_mm, dtype=np.float64))
    if pick == "coverage":
        if inputs is None:
            raise SmasenseError("crosswire.few_shot_slice=coverage needs the inputs' samples")
        return int(np.argmax(coverage_scores(np.column_stack([inputs, d]), n, step))) * step
    c1, c2 = np.r_[0.0, np.cumsum(d)], np.r_[0.0, np.cumsum(d * d)]
    starts = np.arange(0, len(d) - n + 1, step)
    mean = (c1[starts + n] - c1[starts]) / n
    var = (c2[starts + n] - c2[starts]) / n - mean ** 2
    return int(starts[np.argmax(var)])


def grid_cells(x: np.ndarray, lo: np.ndarray, span: np.ndarray, bins: int | None = None) -> np.ndarray:
    """Per row of ``x`` (samples x signals): its cell's flat index in a grid of ``bins`` (default
    :data:`COVERAGE_BINS`) equal cells per signal over ``[lo, lo + span]`` (rows outside: the edge cells)."""
    bins = int(bins or COVERAGE_BINS)
    idx = np.clip(((x - lo) / np.where(span > 0, span, 1.0) * bins).astype(np.int64), 0, bins - 1)
    return np.ravel_multi_index(idx.T, (bins,) * x.shape[1])


def _cells_seen(signals: np.ndarray, length: int, step: int, bins: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Per candidate start ``k * step`` of a piece of ``length`` samples (whole steps): which cells of a
    ``bins``-per-signal grid (:func:`grid_cells`) over the log's range the piece visits (starts x cells, bool),
    and each cell's share of the log's samples (the occupied cells only: bins ** signals grows fast, the
    occupied cells stay few)."""
    x = np.nan_to_num(np.asarray(signals, dtype=np.float64))
    _, cell = np.unique(grid_cells(x, x.min(axis=0), np.ptp(x, axis=0), bins), return_inverse=True)
    cells, blocks, per_piece = int(cell.max()) + 1, len(x) // step, max(length // step, 1)
    visits = np.bincount(np.arange(blocks * step) // step * cells + cell[:blocks * step],
                         minlength=blocks * cells).reshape(blocks, cells)
    cum = np.vstack([np.zeros((1, cells), np.int64), np.cumsum(visits, axis=0)])
    return (cum[per_piece:] - cum[:-per_piece]) > 0, np.bincount(cell, minlength=cells) / len(cell)


def covering_pieces(signals: np.ndarray, length: int, pieces: int, step: int) -> list[tuple[int, int]]:
    """``pieces`` non-overlapping pieces of ``length`` samples (starts every ``step``) chosen greedily so that
    together they visit the most of the log's samples' (signals) cells (:func:`grid_cells`): each next piece the
    one adding the most not yet visited mass (the greedy rule for maximum coverage)."""
    seen_by, mass = _cells_seen(signals, length, step)
    per_piece = max(length // step, 1)
    free, seen, chosen = np.ones(len(seen_by), bool), np.zeros(len(mass), bool), []
    for _ in range(min(pieces, len(seen_by))):
        gain = np.where(free, (seen_by & ~seen) @ mass, -1.0)
        k = int(np.argmax(gain))
        chosen.append(k)
        seen |= seen_by[k]
        free[max(k - per_piece + 1, 0):k + per_piece] = False  # no overlap with the chosen piece
    return [(k * step, length) for k in sorted(chosen)]


def coverage_scores(signals: np.ndarray, n: int, step: int, bins: int | None = None) -> np.ndarray:
    """Per slice start ``k * step`` (``n`` samples, whole steps): the share of the log's samples lying in the
    cells of a ``bins``-per-signal grid (default :data:`COVERAGE_BINS`) over the log's range that the slice
    visits at least once: how much of the wire's operation, weighted by how often it occurs, a model fitted on
    the slice has seen."""
    seen_by, mass = _cells_seen(signals, n, step, bins)
    return seen_by @ mass


def slice_pieces(table, n: int, pick: str, step: int, inputs: tuple[str, ...]) -> list[tuple[int, int]]:
    """``(start, length)`` of the piece(s) of the training log making up the few-shot ``n`` samples: one piece
    (:func:`slice_start`), or :data:`SPREAD_PIECES` equal pieces: for *spread* at evenly spaced starts over the
    whole log (a calibration log that samples the wire's whole operation, not one stretch of it), for
    *covering* those that together visit the most of the log's states (:func:`covering_pieces`)."""
    if pick == "spread":
        length = n // SPREAD_PIECES
        last = max(table.num_rows - length, 0)
        return [(int(s) // step * step, length) for s in np.linspace(0, last, SPREAD_PIECES)]
    if pick == "covering":
        signals = np.column_stack([table.column(c).to_numpy() for c in (*inputs, "d_mm")])
        return covering_pieces(signals, n // SPREAD_PIECES, SPREAD_PIECES, step)
    start = slice_start(table.column("d_mm").to_numpy(), n, pick, step=step,
                        inputs=np.column_stack([table.column(c).to_numpy() for c in inputs]))
    return [(start, n)]


def few_shot_slice(processed_wire: Path, seconds: float, inputs: tuple[str, ...], pick: str = "first",
                   normalization: Normalization | None = None) -> tuple[WindowDataset, Normalization, float]:
    """The windows lying wholly inside ``seconds`` of the training split (chosen by ``pick``, see
    :func:`slice_pieces`), normalized on those seconds (or by ``normalization``); returns them, the
    normalization and the (first piece's) start [s]."""
    import pyarrow as pa

    from smasense.features.windows import WindowSpec

    spec = load_spec(processed_wire)
    rate = float(spec["sample_rate_Hz"])
    n = int(seconds * rate)
    window = WindowSpec(spec["window"]["n_samples"], spec["window"]["lag_samples"])
    log_table = pq.read_table(processed_wire / "train.parquet", columns=[*FEATURES, "d_mm", "window_end"])
    pieces = slice_pieces(log_table, n, pick, int(rate), inputs)
    table = pa.concat_tables([log_table.slice(s, k) for s, k in pieces])
    cols = [table.column(c).to_numpy() for c in FEATURES]
    norm = normalization or Normalization.fit(FEATURES, cols).select(list(inputs))
    x = norm.apply(np.stack([table.column(c).to_numpy() for c in inputs], axis=1)).astype(np.float32)
    piece_start = np.repeat(np.cumsum([0] + [k for _, k in pieces[:-1]]), [k for _, k in pieces])
    ends = np.flatnonzero(table.column("window_end").to_numpy(zero_copy_only=False))
    ends = ends[ends - piece_start[ends] >= window.span_samples]  # no window reaches back before its piece
    if len(ends) < 100:
        raise SmasenseError(f"{processed_wire}: fewer than 100 windows in {seconds:g} s of training data "
                            f"(from {pieces[0][0] / rate:g} s)")
    return WindowDataset(x, table.column("d_mm").to_numpy(), ends, window), norm, pieces[0][0] / rate


@torch.no_grad()
def start_alive(net, train_ds: WindowDataset, probe_windows: int = 4096) -> None:
    """Shift a fresh network's output bias so that, on average over (up to ``probe_windows`` evenly spaced)
    training windows, its output starts at the training mean (``output_bias_mm`` alone sets only the bias, the
    random output weights add their own offset). Why: a ReLU output negative on every window has no gradient
    and never moves; on 60 s whose displacement is mostly near 0 (type 2, the spread slice: mean 0.20 mm, 78 %
    below 0.05 mm) the random offset (-0.28 mm) made it negative everywhere before the first step."""
    x, y = train_ds[torch.linspace(0, len(train_ds) - 1, min(probe_windows, len(train_ds))).long()]
    offset = net.out(net.hidden(x)).squeeze(-1).mean() - net.out.bias
    net.out.bias.copy_(y.double().mean().to(net.out.bias.dtype) - offset)


def few_shot_fit(cfg: DictConfig, source_dir: Path, processed_wire: Path, out_dir: Path, init: bool,
                 normalization: Normalization | None = None):
    """One few-shot model: NN10 (the source's weights where ``init``, else fresh) trained on the slice (normalized
    on it unless ``normalization`` is given), early-stopped on the wire's validation split;
    ``(net, normalization, FitResult, training windows, slice start [s])``."""
    t = cfg.train
    source, card = load_net(Path(source_dir))
    arch = ArchSpec(**{**card["architecture"], "inputs": tuple(card["architecture"]["inputs"])})
    train_ds, norm, start_s = few_shot_slice(Path(processed_wire), float(cfg.crosswire.few_shot_seconds),
                                             arch.inputs, str(cfg.crosswire.few_shot_slice), normalization)
    val_ds = WindowDataset.from_processed(processed_wire, "val", arch.inputs, normalization=norm)
    torch.manual_seed(int(t.seed))
    module = SelfSensingModule(arch, lr=float(t.lr), betas=tuple(t.betas), output_bias_mm=float(train_ds.target.mean()))
    if init:
        module.net.load_state_dict(source.state_dict())
    else:
        start_alive(module.net, train_ds)
    fitted = fit(module, train_ds, val_ds, t, Path(out_dir))
    return module.net.eval(), norm, fitted, train_ds, start_s


def _few_shot(cfg_dict: dict, source_dir: str, processed_wire: str, out_dir: str, init: bool) -> dict:
    torch.set_num_threads(1)
    cfg = OmegaConf.create(cfg_dict)
    net, norm, fitted, train_ds, _ = few_shot_fit(cfg, Path(source_dir), Path(processed_wire), Path(out_dir), init)
    inputs = tuple(net.spec.inputs)
    val, test = (judged.model_rmse_mm(net, Path(processed_wire), split, inputs, norm) for split in ("val", "test"))
    return {"val_rmse_mm": val, "test_rmse_mm": test, "epochs": fitted.epochs, "best_epoch": fitted.best_epoch,
            "fit_seconds": fitted.seconds, "stopped_by": fitted.stopped_by,
            "train_windows": len(train_ds)}


DEAD_SHARE = 0.99   # a transfer whose output is exactly 0 on this share of the windows or more is marked dead


def transfer_findings(result: dict) -> dict:
    """Per transfer (row wire's model on column wire): which of the column wire's baselines it loses to.
    A finding about the wires, not a failed fit: the model was never trained on the column's wire."""
    out: dict = {}
    for i, row in result["transfer_rmse_mm"].items():
        for j, rmse_mm in row.items():
            if i != j:
                base = result["per_wire"][j]["baselines_rmse_mm"]
                out.setdefault(i, {})[j] = [k for k in bl.BASELINES if rmse_mm >= base[k]["test"]]
    return out


def input_offset_sigma(model_norm: Normalization, processed_wire: Path) -> dict[str, float]:
    """Per input: how many of the model's training standard deviations the wire's training mean lies from the
    model's (beyond a few, the sigmoids saturate and the unchanged model outputs a constant)."""
    wire_norm = Normalization.from_dict(load_spec(processed_wire)["normalization"])
    return {n: (wire_norm.mean[wire_norm.names.index(n)] - m) / s
            for n, m, s in zip(model_norm.names, model_norm.mean, model_norm.std)}




def saved_few_shot_net(model_dir: Path, source_card: dict):
    """The few-shot model as :func:`~smasense.nets.train.fit` saved it (``best.ckpt``: the module's state)."""
    arch = ArchSpec(**{**source_card["architecture"], "inputs": tuple(source_card["architecture"]["inputs"])})
    module = SelfSensingModule(arch)
    module.load_state_dict(torch.load(Path(model_dir) / "best.ckpt", weights_only=True)["state_dict"])
    return module.net.eval()


def add_few_shot_baselines(runs: dict, processed_wire: Path, seconds: float, pick: str, source_card: dict,
                           full: dict, b: DictConfig, model_dirs: dict[str, Path]) -> None:
    """Baselines fitted on the same few seconds (same normalization) as the few-shot models, the verdicts
    on the saved models (``model_dirs``: per kind; re-evaluated on the judged split, an error where the
    training run's figure disagrees), and how far each model is from the wire's full-data model (test RMSE
    ratio)."""
    inputs = tuple(source_card["architecture"]["inputs"])
    train_ds, norm, start_s = few_shot_slice(processed_wire, seconds, inputs, pick)
    runs["slice_start_s"] = start_s
    splits = {s: WindowDataset.from_processed(processed_wire, s, inputs, normalization=norm) for s in ("val", "test")}
    scores = bl.score(bl.window_baselines(train_ds), splits)
    split = bl.judge_split(b)
    runs["baselines_rmse_mm"] = scores
    runs["judged_on"] = split
    for kind in FEW_SHOT_KINDS:
        r = runs[kind]
        r["judged_rmse_mm"] = judged.reevaluated_rmse_mm(
            str(model_dirs[kind]), saved_few_shot_net(model_dirs[kind], source_card), processed_wire, split, inputs,
            norm, r[f"{split}_rmse_mm"])
        r["verdict"] = bl.verdict(r["judged_rmse_mm"], {k: v[split] for k, v in scores.items()},
                                  float(b.min_improvement))
        r["test_rmse_vs_full_data"] = r["test_rmse_mm"] / full["test_rmse_mm"]


def failed_fits(result: dict, model: str, b: DictConfig) -> list[tuple[str, str]]:
    """``(model name, message)`` for every trained model of the stage that does not clearly beat its baselines
    (recorded in ``result["failed_fits"]``)."""
    out = []
    margin = float(b.min_improvement)
    for w, m in result["per_wire"].items():
        split = m["judged_on"]
        if not m["verdict"]["passed"]:
            out.append((model, bl.failed_fit_message(f"{model} on {w}", m["judged_rmse_mm"],
                                                     {k: v[split] for k, v in m["baselines_rmse_mm"].items()},
                                                     margin, split)))
    fs = result["few_shot"]
    for w, runs in fs["targets"].items():
        split = runs["judged_on"]
        for kind in ("fine_tuned", "scratch"):
            if not runs[kind]["verdict"]["passed"]:
                out.append((f"{model}_few_shot_{kind}", bl.failed_fit_message(
                    f"few-shot {kind.replace('_', '-')} {model} on {w} ({fs['seconds']:g} s)",
                    runs[kind]["judged_rmse_mm"], {k: v[split] for k, v in runs["baselines_rmse_mm"].items()},
                    margin, split)))
    result["failed_fits"] = [msg for _, msg in out]
    return out


def _verdict_cell(verdict: dict) -> str:
    return f"{verdict['vs_linear']:.2f} {bl.warn_mark(verdict['passed'])}"


def markdown(result: dict) -> str:
    wires, fs = result["wires"], result["few_shot"]
    lines = ["# Cross-wire generalization (NN10)", ""]
    if result["failed_fits"]:
        lines += ["> **WARNING: failed fits** (a model that does not clearly beat a trivial baseline):", ">"]
        lines += [f"> - {msg}" for msg in result["failed_fits"]] + [""]
    split = result["per_wire"][wires[0]]["judged_on"]
    margin = result["per_wire"][wires[0]]["verdict"]["min_improvement"]
    lines += [f"Beside every model: the training-mean constant and a linear least-squares fit on the window's inputs, "
              f"fitted on the same training data. *model / linear* is judged on the {split} split: a model must be "
              f"at least {100 * margin:g} % below the better baseline (`baselines.min_improvement`).", "",
              "| wire | train RMSE [mm] | val RMSE [mm] | test RMSE [mm] | val [% max] | paper train / val [mm] | "
              f"constant {split} / test [mm] | linear {split} / test [mm] | model / linear ({split}) |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for w in wires:
        m = result["per_wire"][w]
        paper = PAPER_RMSE_MM.get(w)
        c, lin = m["baselines_rmse_mm"]["constant"], m["baselines_rmse_mm"]["linear"]
        lines.append(f"| {w} | {m['train_rmse_mm']:.4f} | {m['val_rmse_mm']:.4f} | {m['test_rmse_mm']:.4f} | "
                     f"{m['val_rmse_pct_of_max']:.2f} | {f'{paper[0]:.3f} / {paper[1]:.3f}' if paper else '-'} | "
                     f"{c[split]:.4f} / {c['test']:.4f} | {lin[split]:.4f} / {lin['test']:.4f} | "
                     f"{_verdict_cell(m['verdict'])} |")
    marks = {(): "", ("linear",): " (> linear)", ("constant", "linear"): " (**> constant**)",
             ("constant",): " (**> constant**)"}
    lines += ["", "## Transfer matrix: test RMSE [mm] of the model trained on the row's wire, unchanged, on the "
              "column's wire", "", "Findings, not failed fits: *(> linear)* / *(> constant)* mark a transfer that "
              "does no better than the column wire's own linear fit / training-mean constant; *outputs 0*: the "
              "model's ReLU output is dead on the column wire's inputs (its RMSE is then the RMS of that wire's "
              "targets).", "",
              "| trained on \\ tested on | " + " | ".join(wires) + " |", "|---|" + "---:|" * len(wires)]
    for i in wires:
        dead = result.get("transfer_zero_output_share", {}).get(i, {})
        cells = [f"{result['transfer_rmse_mm'][i][j]:.4f}"
                 + marks[tuple(result["transfer_findings"].get(i, {}).get(j, ()))]
                 + (f" (outputs 0 on {100 * dead[j]:.0f} % of windows)" if dead.get(j, 0.0) >= DEAD_SHARE else "")
                 for j in wires]
        lines.append(f"| {i} | " + " | ".join(cells) + " |")
    for k in bl.BASELINES:
        lines.append(f"| *{k} baseline of the column's wire* | "
                     + " | ".join(f"{result['per_wire'][j]['baselines_rmse_mm'][k]['test']:.4f}" for j in wires) + " |")
    lines += ["", "Inputs of the column's wire in the row model's units: its mean R and P, in standard deviations of "
              "the row's training data from their mean (an unchanged model saturates far outside its range).", "",
              "| trained on \\ tested on | " + " | ".join(wires) + " |", "|---|" + "---:|" * len(wires)]
    for i in wires:
        off = result["transfer_input_offset_sigma"][i]
        lines.append(f"| {i} | " + " | ".join(", ".join(f"{n.split('_')[0]} {z:+.1f}" for n, z in off[j].items())
                                              for j in wires) + " |")
    spread_note = f" (the first of {SPREAD_PIECES} equal pieces evenly spaced over the log)" \
        if fs["slice"] == "spread" else ""
    lines += ["", f"## Few-shot calibration: {fs['seconds']:g} s of the target wire's log, test RMSE [mm]", "",
              f"The {fs['seconds']:g} s: `{fs['slice']}` (`crosswire.few_shot_slice`), starting at *from* in the "
              f"training log{spread_note}. Baselines fitted on the same {fs['seconds']:g} s. *vs full data*: test "
              "RMSE over that of the wire's NN10 trained on its whole training log.", "",
              "| target wire | from [s] | type-1 model unchanged | fine-tuned | scratch | constant | linear | "
              f"fine-tuned / linear ({split}) | scratch / linear ({split}) | fine-tuned vs full data | "
              "scratch vs full data | fine-tuned / scratch |", "|---|" + "---:|" * 11]
    for w, r in fs["targets"].items():
        ft, sc = r["fine_tuned"], r["scratch"]
        lines.append(f"| {w} | {r['slice_start_s']:g} | {result['transfer_rmse_mm'][fs['source']][w]:.4f} | {ft['test_rmse_mm']:.4f} | "
                     f"{sc['test_rmse_mm']:.4f} | {r['baselines_rmse_mm']['constant']['test']:.4f} | "
                     f"{r['baselines_rmse_mm']['linear']['test']:.4f} | {_verdict_cell(ft['verdict'])} | "
                     f"{_verdict_cell(sc['verdict'])} | {ft['test_rmse_vs_full_data']:.2f}x | "
                     f"{sc['test_rmse_vs_full_data']:.2f}x | {ft['test_rmse_mm'] / sc['test_rmse_mm']:.2f} |")
    return "\n".join(lines) + "\n"


def check_names(c: DictConfig, b: DictConfig) -> None:
    """The stage's names, before any work: the few-shot slice, the few-shot source among the wires, the
    judged split."""
    if str(c.few_shot_slice) not in SLICE_PICKS:
        raise SmasenseError(f"crosswire.few_shot_slice must be one of {', '.join(SLICE_PICKS)}, got {c.few_shot_slice!r}")
    if str(c.few_shot_source) not in list(c.wires):
        raise SmasenseError(f"crosswire.few_shot_source {c.few_shot_source!r} is not one of crosswire.wires "
                            f"({', '.join(map(str, c.wires))})")
    bl.judge_split(b)


def few_shot_config(c: DictConfig, common: list[str]) -> dict:
    """The few-shot fits' config: the source wire's training config with ``crosswire.few_shot_train`` over it."""
    train_cfg = OmegaConf.to_container(compose_config("train", [f"wire={c.few_shot_source}", *common]), resolve=True)
    train_cfg["train"].update(OmegaConf.to_container(c.few_shot_train, resolve=True))
    train_cfg["crosswire"] = {"few_shot_seconds": float(c.few_shot_seconds), "few_shot_slice": str(c.few_shot_slice)}
    return train_cfg


def train_and_few_shot(c: DictConfig, trainings: list, few_shots: list, source_trained_here: bool) -> list[dict]:
    """Run the per-wire trainings and the few-shot fits (joblib-delayed calls), ``crosswire.n_jobs`` at a time;
    the few-shot fits' results. One pool where the few-shot source is trained already: the short few-shot fits
    fill the core that the shorter of two trainings leaves idle."""
    pool = Parallel(n_jobs=int(c.n_jobs))
    if source_trained_here:  # the few-shot fits start from the source's model: train it first
        pool(trainings)
        return pool(few_shots)
    return pool(trainings + few_shots)[len(trainings):]


def run_stage(cfg: DictConfig) -> dict:
    from smasense.tracking.mlflow_utils import log_processed_datasets, stage_run

    c = cfg.crosswire
    wires, model = list(c.wires), str(c.model)
    check_names(c, cfg.baselines)
    models, processed = Path(cfg.paths.models), Path(cfg.paths.processed)
    common = [f"model={model}", f"profile={cfg.profile.name}", "train.progress_bar=false",
              f"paths.params_file={cfg.paths.params_file or 'null'}",
              f"paths.processed={processed}", f"paths.models={models}", "tracking.experiment=crosswire",
              *(["tracking.enabled=false"] if not cfg.tracking.get("enabled", True) else [])]
    to_train = [w for w in wires if not (w in c.reuse_trained and (models / w / model / "model_card.json").exists())]
    source = str(c.few_shot_source)
    jobs = [(w, init) for w in wires if w != source for init in (True, False)]
    few_shot_cfg = few_shot_config(c, common)
    runs = train_and_few_shot(c, [delayed(_train_wire)([f"wire={w}", *common]) for w in to_train], [
        delayed(_few_shot)(few_shot_cfg, str(models / source / model), str(processed / w),
                           str(models / w / f"{model}_few_shot_{'fine_tuned' if init else 'scratch'}"), init)
        for w, init in jobs], source_trained_here=source in to_train)
    result: dict = {"wires": wires, "model": model, "per_wire": {}, "transfer_rmse_mm": {}}
    nets = {w: load_net(models / w / model) for w in wires}
    b = cfg.baselines
    for w, (net, card) in nets.items():
        result["per_wire"][w] = {k: card["metrics"][k] for k in ("train_rmse_mm", "val_rmse_mm", "test_rmse_mm",
                                                                 "val_rmse_pct_of_max")}
        result["per_wire"][w]["paper_train_val_mm"] = PAPER_RMSE_MM.get(w)
        result["per_wire"][w].update(judged.wire_baselines(processed / w, models / w / model, net, card, b))
    for i, (net, card) in nets.items():
        norm = Normalization.from_dict(card["normalization"])
        inputs = tuple(card["architecture"]["inputs"])
        outputs = {j: judged.split_predictions(net, processed / j, "test", inputs, norm) for j in wires}
        result["transfer_rmse_mm"][i] = {j: rmse(pred, true) for j, (pred, true) in outputs.items()}
        result.setdefault("transfer_zero_output_share", {})[i] = {
            j: judged.zero_share(pred) for j, (pred, _) in outputs.items() if j != i}
    result["transfer_findings"] = transfer_findings(result)
    result["transfer_input_offset_sigma"] = {  # why an unchanged model collapses: its inputs leave its range
        i: {j: input_offset_sigma(Normalization.from_dict(card["normalization"]), processed / j) for j in wires}
        for i, (_, card) in nets.items()}
    result["few_shot"] = {"source": source, "seconds": float(c.few_shot_seconds), "slice": str(c.few_shot_slice),
                          "targets": {}}
    for (w, init), r in zip(jobs, runs):
        result["few_shot"]["targets"].setdefault(w, {})["fine_tuned" if init else "scratch"] = r
    for w, r in result["few_shot"]["targets"].items():
        add_few_shot_baselines(r, processed / w, float(c.few_shot_seconds), str(c.few_shot_slice), nets[source][1],
                               result["per_wire"][w], b,
                               {kind: models / w / f"{model}_few_shot_{kind}" for kind in FEW_SHOT_KINDS})
    failed = failed_fits(result, model, b)
    reports = Path(cfg.paths.reports)
    atomic_write_bytes(reports / "crosswire.json", json.dumps(result, indent=2).encode())
    atomic_write_bytes(reports / "crosswire.md", markdown(result).encode())
    with stage_run(cfg.tracking, run_name="crosswire", params=stage_params(cfg),
                   tags={"stage": "crosswire", "wire": ",".join(wires), "architecture": model}) as mlf:
        if mlf:
            for i in wires:
                mlf.log_metrics({f"transfer.{i}_on_{j}.test_rmse_mm": v for j, v in result["transfer_rmse_mm"][i].items()})
                mlf.log_metrics({f"{i}.{k}": v for k, v in result["per_wire"][i].items() if isinstance(v, float)})
                m = result["per_wire"][i]
                mlf.log_metrics({f"{i}.vs_linear": m["verdict"]["vs_linear"],
                                 f"{i}.passed_baselines": float(m["verdict"]["passed"]),
                                 **{f"{i}.{k}_baseline.{s}_rmse_mm": v for k, by in m["baselines_rmse_mm"].items()
                                    for s, v in by.items()}})
            fs = result["few_shot"]
            for w, r in fs["targets"].items():
                mlf.log_metrics({f"few_shot.{w}.{kind}.{k}": r[kind][k] for kind in FEW_SHOT_KINDS
                                 for k in ("test_rmse_mm", "test_rmse_vs_full_data")})
                # the few-shot fits have no run of their own: what they learned from, on the stage's run
                log_processed_datasets(mlf, processed / w, f"{w}-few-shot-{fs['seconds']:g}s-{fs['slice']}",
                                       training_part=f"{fs['slice']} slice of {fs['seconds']:g} s from "
                                                     f"{r['slice_start_s']:g} s")
            mlf.log_artifact(str(reports / "crosswire.md"))
            mlf.log_artifact(str(reports / "crosswire.json"))
    gated = [msg for what, msg in failed if what in set(b.required)]
    for what, msg in failed:
        log.warning("%s", msg)
    if gated:  # after the reports: they show why
        raise bl.FailedFitError("; ".join(gated) + f" (see {reports / 'crosswire.md'})")
    return result
