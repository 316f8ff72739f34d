"""The reproduced Table 1: accuracy and cost of every architecture, beside the paper's figures.

Reads the model cards under ``models/<wire>/`` and writes ``reports/table1.json`` and ``reports/table1.md``:
every model beside the training-mean constant and a linear least-squares fit on the window's R and P (failed
fits flagged, and an error for the models the pipeline uses downstream; an R-only model also beside the line on R), the checks the paper makes (R and P against R alone, recurrent against simple H1, NN10's accuracy),
the accuracy-versus-cost and NN5-versus-NN10 figures, and an MLflow run.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from omegaconf import DictConfig

from smasense.config import stage_params
from smasense.errors import SmasenseError
from smasense.features.dataset import WindowDataset
from smasense.nets import baselines as bl
from smasense.nets import judged
from smasense.profiling import embedded_estimate as estimate
from smasense.targets import PAPER_NN10_VAL_PCT_OF_MAX as PAPER_NN10_VAL_PCT, PAPER_RECURRENT_GAIN_PCT
from smasense.util.io import atomic_write_bytes

log = logging.getLogger(__name__)
R_VS_RP_PAIRS = (("nn01", "nn06"), ("nn02", "nn07"), ("nn03", "nn08"), ("nn04", "nn09"), ("nn05", "nn10"))


def embedded_column(wire: str, name: str, card: dict, mcu_profile: dict | None) -> dict:
    """The Cortex-M7 time if the export stage profiled this model: the estimated cycle bracket of its executed
    instructions (``embedded_ms`` is the bracket's high end), with the instruction count; else the labelled
    MAC estimate."""
    key = f"{wire}/{name}"
    if mcu_profile and key in mcu_profile.get("models", {}):
        ours = mcu_profile["models"][key]["smasense"]
        ms = ours["time_ms_at_200MHz"]
        return {"embedded_ms": ms["high"], "embedded_ms_low": ms["low"], "embedded_ms_high": ms["high"],
                "embedded_source": "emulated Cortex-M7 (estimated cycles of the executed instructions)",
                "m7_instructions": ours["instructions_per_inference"]}
    return {"embedded_ms": card["metrics"]["embedded_estimate_ms"], "embedded_source": "estimate (MAC-based)"}


def _embedded_cell(r: dict) -> str:
    if "m7_instructions" in r:
        return f"{r['embedded_ms_low']:.4f}-{r['embedded_ms_high']:.4f} ({r['m7_instructions']} instr.)"
    return f"{r['embedded_ms']:.3f}*"


def collect_rows(models_dir: Path, wire: str, mcu_profile: dict | None = None) -> list[dict]:
    rows = []
    for card_path in sorted((models_dir / wire).glob("*/model_card.json")):
        card = json.loads(card_path.read_text())
        m, a = card["metrics"], card["architecture"]
        paper = card.get("paper") or {}
        rows.append({
            "name": card["name"], "inputs": a["inputs"],
            "h1": f"{a['h1_units']} ({a['h1_kind']})", "h2": f"{a['h2_units']} ({a['h2_kind']})" if a["h2_units"] else "-",
            "parameters": card["cost"]["parameters"], "macs": card["cost"]["macs"],
            "torch_latency_us": m["torch_latency_us"], "onnxruntime_latency_us": m["onnxruntime_latency_us"],
            **embedded_column(wire, card["name"], card, mcu_profile),
            "train_rmse_mm": m["train_rmse_mm"], "val_rmse_mm": m["val_rmse_mm"],
            "test_rmse_mm": m.get("test_rmse_mm"), "val_rmse_pct_of_max": m["val_rmse_pct_of_max"],
            "epochs": m["epochs"], "stopped_by": card.get("stopped_by"), "train_seconds": m["train_seconds"],
            "inits": card.get("inits") or [], "chosen_init": int(m.get("init_seed_offset", 0)),
            "paper_row": paper.get("table_row"), "paper_train_rmse_mm": paper.get("train_rmse_mm"),
            "paper_val_rmse_mm": paper.get("val_rmse_mm"), "paper_execution_ms": paper.get("execution_time_ms"),
        })
    if not rows:
        raise SmasenseError(f"{models_dir / wire}: no trained models (run pipelines/train.py first)")
    return sorted(rows, key=lambda r: (r["paper_row"] is None, r["paper_row"] or 0, r["name"]))


def add_baselines(rows: list[dict], processed_wire: Path, b, models_wire: Path) -> list[tuple[str, str]]:
    """Score every row beside its baselines (fitted on the wire's training split) on the table's splits, and
    judge the saved weights (``models_wire/<name>/``, re-evaluated on the judged split; an error where the card
    disagrees); returns ``(model name, message)`` for every failed fit.

    Every row is judged against the training-mean constant and the linear fit on the window's R and P (``linear``:
    what every model could read, issue 11): a network on R alone that does not clearly beat that line is a failed
    fit, however well it fits R. Such a row also shows the line on its own inputs (``linear_own_inputs``), which
    tells a training that failed from inputs that do not carry the displacement."""
    from smasense.features.normalization import Normalization
    from smasense.features.preprocess import FEATURES
    from smasense.nets.train import load_net

    scored: dict[tuple[str, ...], dict] = {}  # the R-only rows share one fit, the R-and-P rows another
    split, margin, failed = bl.judge_split(b), float(b.min_improvement), []

    def baselines_on(inputs: tuple[str, ...]) -> dict:
        if inputs not in scored:
            splits = {s: WindowDataset.from_processed(processed_wire, s, inputs) for s in ("train", "val", split)}
            scored[inputs] = bl.score(bl.window_baselines(splits["train"]), splits)
        return scored[inputs]

    for r in rows:
        inputs = tuple(r["inputs"])
        r["baselines_rmse_mm"] = dict(baselines_on(tuple(FEATURES)))
        if inputs != tuple(FEATURES):
            r["baselines_rmse_mm"]["linear_own_inputs"] = baselines_on(inputs)["linear"]
        at_split = {k: v[split] for k, v in r["baselines_rmse_mm"].items()}
        net, card = load_net(models_wire / r["name"])
        model_mm = judged.reevaluated_rmse_mm(f"{models_wire / r['name']}", net, processed_wire, split, inputs,
                                          Normalization.from_dict(card["normalization"]), r[f"{split}_rmse_mm"])
        r["verdict"] = {**bl.verdict(model_mm, at_split, margin), "judged_on": split, "judged_rmse_mm": model_mm,
                        "judged": "saved weights, re-evaluated"}
        if not r["verdict"]["passed"]:
            failed.append((r["name"], bl.failed_fit_message(r["name"], model_mm, at_split, margin, split)))
    return failed


def checks(rows: list[dict]) -> list[dict]:
    by = {r["name"]: r for r in rows}
    out = []
    if "nn10" in by:
        pct = by["nn10"]["val_rmse_pct_of_max"]
        out.append({"check": f"NN10 validation RMSE <= {PAPER_NN10_VAL_PCT} % of max displacement",
                    "measured": f"{pct:.3f} %", "pass": bool(pct <= PAPER_NN10_VAL_PCT)})
    for r_only, r_p in R_VS_RP_PAIRS:
        if r_only in by and r_p in by:
            a, b = by[r_only]["val_rmse_mm"], by[r_p]["val_rmse_mm"]
            out.append({"check": f"R and P better than R alone: {r_p.upper()} vs {r_only.upper()}",
                        "measured": f"{b:.4f} vs {a:.4f} mm", "pass": bool(b < a)})
    if "nn08" in by and "nn10" in by:
        a, b = by["nn08"]["val_rmse_mm"], by["nn10"]["val_rmse_mm"]
        out.append({"check": "recurrent H1 better than simple H1: NN10 vs NN8", "measured": f"{b:.4f} vs {a:.4f} mm "
                    f"({100 * (1 - b / a):.1f} % lower; paper {PAPER_RECURRENT_GAIN_PCT} %)", "pass": bool(b < a)})
    return out


def _pair(row: dict, baseline: str) -> str:
    b = row["baselines_rmse_mm"].get(baseline)
    return "-" if b is None else f"{b['train']:.4f} / {b['val']:.4f}"


def _stop_cell(r: dict) -> str:
    """Epochs and how the kept fit stopped; for a network fitted from several starts, which one was kept and the
    validation RMSE range over all of them (the spread a single start would leave to chance)."""
    cell = f"{r['epochs']:.0f} ({r['stopped_by'] or '?'})"
    inits = r.get("inits") or []
    if len(inits) > 1:
        vals = [i["val_rmse_mm"] for i in inits if i.get("val_rmse_mm") is not None]
        cell += f"; start {r['chosen_init'] + 1} of {len(inits)}, val {min(vals):.4f}-{max(vals):.4f}"
        if len(vals) < len(inits):
            cell += f", {len(inits) - len(vals)} diverged"
    return cell


def _fmt(x, spec):
    return "-" if x is None else format(x, spec)


def markdown(rows: list[dict], wire: str, check_rows: list[dict], profile: str, failed: list[str] = ()) -> str:
    lines = [f"# Table 1 reproduced: self-sensing architectures on wire {wire} (profile {profile})", ""]
    if failed:
        lines += ["> **WARNING: failed fits** (a model that does not clearly beat a trivial baseline):", ">"]
        lines += [f"> - {msg}" for msg in failed] + [""]
    split = rows[0]["verdict"]["judged_on"]
    lines += [
             "Measured here on the simulated rig; the paper's figures (type 1 wire, real rig, STM32H743 at 200 MHz) "
             "beside them. Latencies: one window, one thread, median of many calls. Embedded column: "
             + ("a low-high bracket: the estimated cycles at 200 MHz of the instructions executed on an emulated "
                "Cortex-M7 (export stage; cost model with latencies, stalls, VDIV and branch costs, sources in "
                "smasense.profiling.m7_cycles), the instruction count beside it."
                if any("emulated" in r["embedded_source"] for r in rows) else "")
             + ("" if all("emulated" in r["embedded_source"] for r in rows)
                else " Values marked * are a **MAC-based estimate, not a measurement** (the export stage's emulated "
                     "Cortex-M7 profile replaces them when arm-none-eabi-gcc is installed)."),
             "", "Baselines beside every model, fitted on the same training data: the training-mean constant and a "
             "linear least-squares fit on the window's R and P, the signals every model could read. *model / linear* "
             f"is judged on the {split} split: a model must be at least "
             f"{100 * rows[0]['verdict']['min_improvement']:g} % below the best baseline "
             "(`baselines.min_improvement`). An R-only model is also shown beside the line on R alone (*R-only "
             "line*): one that beats that line but not the R and P line has learned R well, but R alone does not "
             "carry the displacement. A network trained by full-batch L-BFGS (simple H1) is fitted from several starts "
             "(`train.optimizer.inits_by_kind`) and the one with the lowest validation loss kept: *epochs* says which, "
             "and the validation RMSE over all its starts (on the validation windows early stopping reads, every "
             "`train.val_stride`-th: the val column scores them all).", "",
             "| NN | inputs | H1 sigmoid | H2 ReLU | params | MACs | torch [µs] | onnxruntime [µs] | embedded [ms] (est.) | "
             "train RMSE [mm] | val RMSE [mm] | val [% max] | epochs (stopped by) | constant train / val [mm] | "
             f"linear (R, P) train / val [mm] | R-only line train / val [mm] | model / linear ({split}) | "
             "paper train / val [mm] | paper exec [ms] |",
             "|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        paper = (f"{r['paper_train_rmse_mm']:.3f} / {r['paper_val_rmse_mm']:.3f}" if r["paper_row"] else "-")
        lines.append(
            f"| {r['name'].upper()} | {', '.join(i.split('_')[0] for i in r['inputs'])} | {r['h1']} | {r['h2']} | "
            f"{r['parameters']} | {r['macs']} | {r['torch_latency_us']:.1f} | {r['onnxruntime_latency_us']:.1f} | "
            f"{_embedded_cell(r)} | {r['train_rmse_mm']:.4f} | "
            f"{r['val_rmse_mm']:.4f} | {r['val_rmse_pct_of_max']:.2f} | {_stop_cell(r)} | "
            f"{_pair(r, 'constant')} | {_pair(r, 'linear')} | {_pair(r, 'linear_own_inputs')} | "
            f"{r['verdict']['vs_linear']:.2f} {bl.warn_mark(r['verdict']['passed'])} | {paper} | "
            f"{_fmt(r['paper_execution_ms'], '.2f')} |")
    if not all("emulated" in r["embedded_source"] for r in rows):
        lines += ["", f"\\* MAC-based estimate ({estimate.CYCLES_PER_MAC:g} cycles per MAC, "
                      f"{estimate.CYCLES_PER_SIGMOID:g} per sigmoid, {estimate.CYCLES_PER_RELU:g} per ReLU, at "
                      f"{estimate.CPU_HZ / 1e6:g} MHz: smasense.profiling.embedded_estimate)."]
    lines += ["", "## Checks against the paper's claims", "", "| claim | measured | holds |", "|---|---|---|"]
    lines += [f"| {c['check']} | {c['measured']} | {'yes' if c['pass'] else '**no**'} |" for c in check_rows]
    return "\n".join(lines) + "\n"


def run_stage(cfg: DictConfig) -> dict:
    from smasense.nets import figures
    from smasense.tracking.mlflow_utils import stage_run

    wire = str(cfg.table1.wire)
    bl.judge_split(cfg.baselines)  # before any work
    models_dir, reports = Path(cfg.paths.models), Path(cfg.paths.reports)
    mcu_path = reports / "mcu_profile.json"
    mcu = json.loads(mcu_path.read_text()) if mcu_path.exists() else None
    rows = collect_rows(models_dir, wire, mcu)
    failed = add_baselines(rows, Path(cfg.paths.processed) / wire, cfg.baselines, models_dir / wire)
    check_rows = checks(rows)
    result = {"wire": wire, "rows": rows, "checks": check_rows, "failed_fits": [msg for _, msg in failed]}
    atomic_write_bytes(reports / "table1.json", json.dumps(result, indent=2).encode())
    atomic_write_bytes(reports / "table1.md", markdown(rows, wire, check_rows, str(cfg.profile.name),
                                                            result["failed_fits"]).encode())
    points = [{k: r[k] for k in ("name", "macs", "parameters", "val_rmse_mm", "train_rmse_mm", "embedded_ms")}
              for r in rows]  # `dvc plots show`: accuracy against cost
    atomic_write_bytes(reports / "plots" / "table1.json", json.dumps(points, indent=2).encode())
    fig_dir = reports / "figures" / "sweep"
    paths = [figures.accuracy_vs_cost(rows, fig_dir / "accuracy_vs_cost.png")]
    names = {r["name"] for r in rows}
    if {"nn05", "nn10"} <= names:
        val = pq.read_table(Path(cfg.paths.processed) / wire / "val.parquet", columns=["R_ohm", "d_mm", "window_end"])
        keep = val.column("window_end").to_numpy(zero_copy_only=False)
        step = max(1, int(keep.sum() // 40_000))
        plane = {c: val.column(c).to_numpy()[keep][::step] for c in ("R_ohm", "d_mm")}
        preds = {n.upper(): np.load(models_dir / wire / n / "predictions_val.npz")["d_pred_mm"][::step]
                 for n in ("nn05", "nn10")}
        paths.append(figures.rd_plane(plane, preds, fig_dir / "nn05_vs_nn10_rd_plane.png",
                                      "R-D plane: R only (NN5) vs R and P (NN10), validation data"))
    with stage_run(cfg.tracking, run_name=f"table1-{wire}", params=stage_params(cfg),
                   tags={"stage": "sweep", "wire": wire, "table": "table1",
                         "architecture": ",".join(r["name"] for r in rows)}) as mlf:
        if mlf:
            for r in rows:
                mlf.log_metrics({f"{r['name']}.val_rmse_mm": r["val_rmse_mm"],
                                 f"{r['name']}.val_rmse_pct_of_max": r["val_rmse_pct_of_max"],
                                 f"{r['name']}.vs_linear": r["verdict"]["vs_linear"],
                                 f"{r['name']}.passed_baselines": float(r["verdict"]["passed"]),
                                 **{f"{r['name']}.{k}_baseline.val_rmse_mm": v["val"]
                                    for k, v in r["baselines_rmse_mm"].items()}})
            mlf.log_artifact(str(reports / "table1.md"))
            mlf.log_artifact(str(reports / "table1.json"))
            for p in paths:
                mlf.log_artifact(str(p), artifact_path="figures")
    for _, msg in failed:
        log.warning("%s", msg)
    gated = [msg for name, msg in failed if name in set(cfg.baselines.required)]
    if gated:  # after the reports: they show why
        raise bl.FailedFitError(f"wire {wire}: " + "; ".join(gated) + f" (see {reports / 'table1.md'})")
    return result
