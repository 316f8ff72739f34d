"""The ``report`` stage: ``reports/REPORT.md``, what a reviewer reads first.

It stitches the stages' own reports (each written where it was measured) into one page with the
paper's figures beside ours and the figures as PNG files, and names the exported model it reports on
(file hash and MLflow run) so that the report, the export and MLflow can be checked against each other.
"""

from __future__ import annotations

import json
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from smasense import targets
from smasense.errors import SmasenseError
from smasense.util.io import atomic_write_bytes, file_sha256

SECTIONS = (("table1.md", "Table 1: architectures, accuracy and cost"), ("crosswire.md", "Cross-wire generalization"),
            ("calibrate.md", "Cross-wire calibration: one shared model"), ("export.md", "Export and embedded profile"), ("closed_loop.md", "Closed-loop control (Table 2)"))


# README's results table sits between these lines; the report stage rewrites what is between them.
README_BEGIN = "<!-- results: written by the report stage from reports/*.json (smasense.report); edits are overwritten -->"
README_END = "<!-- end of results -->"


def _load(reports: Path, name: str) -> dict:
    path = reports / name
    if not path.is_file():
        raise SmasenseError(f"{path}: missing (run the pipeline: dvc repro)")
    return json.loads(path.read_text())


def _embedded_row(mcu: dict, wire: str, model: str) -> tuple[str, str]:
    target = (f"≤ {targets.M7_MAX_INSTRUCTIONS_PER_INFERENCE:,}; ≤ {targets.M7_MAX_INSTRUCTIONS_PER_TICK:,}")
    m = mcu.get("models", {}).get(f"{wire}/{model}")
    if not mcu.get("available") or m is None:
        return (f"**not measured** ({mcu.get('reason', 'no profile')}): Table 1's embedded column holds MAC-based "
                "estimates", target)
    emx = (m.get("emx_onnx_cgen") or {}).get("instructions_per_inference")
    return (f"{m['smasense']['instructions_per_inference']:,} instructions per inference"
            + (f" (emx-onnx-cgen: {emx:,})" if emx else "")
            + f"; {m['smasense']['instructions_per_tick']:,} per streaming tick", target)


NOT_HERE = "not in these reports"


def _model_rows(table1: dict) -> tuple[dict, list[str]]:
    """Table 1's rows by model name, and a note for each model the README's table compares that is absent
    (a smoke or partial sweep trains fewer): those cells say so, the rest render."""
    rows = {r["name"]: r for r in table1["rows"]}
    return rows, [f"NN{int(m[2:])} (Table 1 has {', '.join(sorted(rows)) or 'no model'})"
                  for m in ("nn05", "nn08", "nn10") if m not in rows]


def _val_mm(rows: dict, name: str) -> str:
    """A Table 1 row's validation RMSE [mm], marked where its verdict is a failed fit (never a plain number)."""
    if name not in rows:
        return NOT_HERE
    failed = not rows[name].get("verdict", {}).get("passed", True)
    return f"{rows[name]['val_rmse_mm']:.4f}" + (" (a failed fit: not below the R and P line)" if failed else "")


def results_table(reports: Path, tolerance_mm: dict) -> str:
    """README's results table, every measured figure read from the committed reports and every paper figure or
    target from :mod:`smasense.targets` (or the config): nothing in it is typed by hand. A model or wire the
    reports do not hold is named in its cell and in a closing note; the rest renders."""
    sim, table1, cross = _load(reports, "simulate.json"), _load(reports, "table1.json"), _load(reports, "crosswire.json")
    export, mcu, loop = _load(reports, "export.json"), _load(reports, "mcu_profile.json"), _load(reports, "closed_loop.json")
    wire = str(table1["wire"])
    if wire not in sim["wires"]:
        raise SmasenseError(f"{reports / 'table1.json'}: wire {wire!r} was not simulated ({reports / 'simulate.json'} "
                            f"has {', '.join(sim['wires'])}): the reports come from different runs (dvc repro)")
    rows, missing = _model_rows(table1)
    per_wire = cross["per_wire"]
    stroke = sim["wires"][wire]["train"]["displacement_max_mm"]
    pairs = [c for c in table1["checks"] if c["check"].startswith("R and P better")]
    better = sum(c["pass"] for c in pairs)
    gain = (f"{100 * (1 - rows['nn10']['val_rmse_mm'] / rows['nn08']['val_rmse_mm']):.0f} % lower RMSE"
            if {"nn08", "nn10"} <= set(rows) else f"{NOT_HERE} (NN8 and NN10 needed)")
    wires = list(per_wire)
    paper_l, paper_s = targets.PAPER_TABLE2["laser"][0], targets.PAPER_TABLE2["self_sensing"][0]
    paper_val = targets.PAPER_NN10_RMSE_MM
    if wire in per_wire:
        nn10 = per_wire[wire]
        nn10_cell = (f"{nn10['val_rmse_mm']:.4f} mm = {nn10['val_rmse_pct_of_max']:.2f} % of the {stroke:.2f} mm "
                     "stroke")
    else:
        nn10_cell = f"{NOT_HERE} (the crosswire stage ran on {', '.join(wires)})"
        missing.append(f"NN10 on {wire} in the crosswire report")
    paper_nn10 = (f"{paper_val[wire][1]} mm = {targets.PAPER_NN10_VAL_PCT_OF_MAX} %" if wire in paper_val
                  else f"– (no paper figure for {wire})")
    lines = [
        f"Measured at profile {sim['profile']}; `reports/REPORT.md` has every table beside the paper's.", "",
        "| what | measured here | paper / target |", "|---|---|---|",
        f"| NN10 validation RMSE, {wire} | {nn10_cell} | {paper_nn10} |",
        f"| R and P against R alone (NN6–10 vs NN1–5) | better in {better} of {len(pairs)} pairs (NN10 "
        f"{_val_mm(rows, 'nn10')} mm vs NN5 {_val_mm(rows, 'nn05')} mm) | better in all five |",
        f"| recurrent against simple H1 (NN10 vs NN8) | {gain} | {targets.PAPER_RECURRENT_GAIN_PCT:.0f} "
        "% lower |",
        f"| NN10 on {' / '.join(wires)} (val) | {' / '.join(format(per_wire[w]['val_rmse_mm'], '.4f') for w in wires)}"
        f" mm | {' / '.join(str(paper_val[w][1]) if w in paper_val else '–' for w in wires)} mm |",
        "| NN10 on an emulated Cortex-M7 | {} | {} |".format(*_embedded_row(mcu, wire, "nn10")),
    ]
    if export["models"]:
        c_net = max(m["c_net_vs_onnxruntime_max_abs_mm"] for m in export["models"])
        c_stream = max(m["c_stream_vs_python_max_abs_mm"] for m in export["models"])
        lines.append(f"| C vs onnxruntime / C stream vs Python (all exported models) | ≤ {c_net:.1e} mm / ≤ "
                     f"{c_stream:.1e} mm | ≤ {tolerance_mm['c_net_vs_onnxruntime']:g} / ≤ "
                     f"{tolerance_mm['c_stream_vs_python']:g} mm |")
    else:
        missing.append("exported models (export.json lists none)")
    key = f"{wire}.paper_multisine.pi_feedforward"
    laser, selfs = loop["rmse_mm"].get(f"{key}.laser"), loop["rmse_mm"].get(f"{key}.self_sensing")
    compiled = [r["realtime_factor"] for r in loop["runs"]
                if r["controller"] == "pi_feedforward" and r["feedback"] == "self_sensing"]
    if laser is not None and selfs is not None:
        lines.append(f"| PI + feedforward, paper's target, {wire}: laser / self-sensing RMSE | {laser:.4f} / {selfs:.4f} mm "
                     f"(ratio {selfs / laser:.2f}) | {paper_l} / {paper_s} mm ({paper_s / paper_l:.2f}; target ≤ "
                     f"{targets.SELF_SENSING_OVER_LASER_MAX}) |")
    gap = loop.get("tracking_gap")
    if gap:
        ref = gap["variants"]["reference"]["rmse_mm"]
        closing = [f"{n} {r['rmse_mm']:.4f} mm" for n, r in gap["variants"].items() if r["closes_gap"]]
        lines.append(f"| why laser tracking differs from the paper's (one change each, `reports/closed_loop.md`) | "
                     f"seed gains {ref:.4f} mm; reach the paper: {', '.join(closing) or 'none'} | {paper_l} mm |")
    if compiled:
        lines.append(f"| closed loop with self-sensing in the loop (compiled PI + feedforward path) | "
                     f"{min(compiled):.0f}–{max(compiled):.0f}x real time | ≥ {targets.CLOSED_LOOP_MIN_REALTIME:.0f}x |")
    lines += [
        f"| simulator throughput (one core) | {sim['realtime_factor']:.0f}x real time | – |",
        f"| isobaric curves vs measured Flexinol (50–200 MPa) | transformation points within "
        f"{sim['isobaric_max_error_K']:.2f} K, recoverable strain within "
        f"{100 * sim['isobaric_max_recoverable_strain_error']:.2f} % | ≤ {targets.ISOBARIC_MAX_ERROR_K:g} K, ≤ "
        f"{100 * targets.ISOBARIC_MAX_STRAIN_ERROR:g} % |",
    ]
    if wire in targets.PAPER_STROKE_MM:
        lines.append(f"| {wire} stroke | {stroke:.2f} mm | {targets.PAPER_STROKE_MM[wire]} mm |")
    if missing:
        lines += ["", f"Not in these reports (their cells say so): {'; '.join(missing)}."]
    return "\n".join(lines)


def write_readme_block(readme: Path, block: str) -> bool:
    """Put ``block`` between README's markers; False (README untouched) where it has none (a copy without them)."""
    if not readme.is_file():
        return False
    text = readme.read_text()
    if README_BEGIN not in text or README_END not in text:
        return False
    head, rest = text.split(README_BEGIN, 1)
    _, tail = rest.split(README_END, 1)
    new = f"{head}{README_BEGIN}\n{block}\n{README_END}{tail}"
    if new != text:
        atomic_write_bytes(readme, new.encode())
    return True


def _demote(markdown: str) -> str:
    """A stage report's headings one level down, under the report's own section."""
    return "\n".join(("#" + line) if line.startswith("#") else line for line in markdown.splitlines())


def run_stage(cfg: DictConfig) -> dict:
    reports, models = Path(cfg.paths.reports), Path(cfg.paths.models)
    missing = [name for name, _ in SECTIONS if not (reports / name).exists()]
    if missing:
        raise SmasenseError(f"{reports}: missing {', '.join(missing)} (run the pipeline: dvc repro)")
    sim = json.loads((reports / "simulate.json").read_text())
    ingest = json.loads((reports / "ingest.json").read_text())
    wire, model = str(cfg.report.wire), str(cfg.report.model)
    card_path = models / wire / model / "model_card.json"
    if not card_path.is_file():  # the model the report names: nothing to report on without it
        raise SmasenseError(f"{card_path}: missing: the reported model (report.wire={wire}, report.model={model}) "
                            "was not trained (dvc repro sweep, or set report.model to a trained one)")
    card = json.loads(card_path.read_text())
    onnx_path = models / "exports" / wire / model / "model.onnx"
    if not onnx_path.is_file():
        raise SmasenseError(f"{onnx_path}: missing: the reported model was not exported (dvc repro export)")
    named = {"wire": wire, "model": model, "onnx": str(onnx_path), "onnx_sha256": file_sha256(onnx_path),
             "model_card_mlflow_run_id": card.get("mlflow_run_id"), "val_rmse_mm": card["metrics"]["val_rmse_mm"]}
    lines = [f"# smasense report (profile {sim['profile']})", "",
             "Self-sensing of SMA wire actuators on the simulated rig, reproducing Koshiya, Rizzello and Motzki "
             "(NN self-sensing, STM32H743 at 1 kHz). Every number below was measured by the pipeline that wrote "
             "this file (`dvc repro`); the paper's figures stand beside them.", "",
             f"Reported model: **{model.upper()} on {wire}**, `{onnx_path}` (sha256 `{named['onnx_sha256'][:16]}…`), "
             f"MLflow run `{named['model_card_mlflow_run_id']}`, validation RMSE {named['val_rmse_mm']:.4f} mm.", "",
             "## Simulated rig and data", "",
             f"- Simulator: {sim['realtime_factor']:.0f}x real time; isobaric calibration within "
             f"{sim['isobaric_max_error_K']:.1f} K of the measured Flexinol curves (target "
             f"{targets.ISOBARIC_MAX_ERROR_K:g} K).",
             f"- Ingest: {ingest['totals']['rows_in']:,} rows in, {ingest['totals']['rows_kept']:,} kept, "
             f"{ingest['totals']['rows_quarantined']:,} quarantined, {ingest['totals']['files_rejected']} file(s) rejected.",
             ""]
    for w in sim["wires"]:
        lines.append(f"- {w}: stroke {sim['wires'][w]['train']['displacement_max_mm']:.2f} mm, hottest "
                     f"{sim['wires'][w]['train']['temperature_max_C']:.0f} °C in training.")
    lines.append("")
    for figure in ("isobaric.png", f"{wire}_loops.png", f"{wire}_fig1_loops.png"):  # drawn only with simulate.figures
        if (reports / "figures" / "simulate" / figure).exists():
            lines += [f"![{figure[:-4]}](figures/simulate/{figure})", ""]
    for name, title in SECTIONS:
        lines += [f"## {title}", "", _demote((reports / name).read_text()), ""]
        if name == "table1.md":
            lines += ["![accuracy vs cost](figures/sweep/accuracy_vs_cost.png)", "",
                      "![NN5 vs NN10](figures/sweep/nn05_vs_nn10_rd_plane.png)", ""]
        if name == "closed_loop.md":
            figs = sorted((reports / "figures" / "closedloop").glob(f"{wire}_paper_multisine_pi_feedforward_*.png"))
            lines += [f"![{p.stem}](figures/closedloop/{p.name})" for p in figs] + [""]
    atomic_write_bytes(reports / "REPORT.md", "\n".join(lines).encode())
    tolerance = OmegaConf.to_container(cfg.export.tolerance_mm, resolve=True)
    write_readme_block(Path(cfg.paths.root) / "README.md", results_table(reports, tolerance))
    atomic_write_bytes(reports / "report.json", json.dumps({"reported_model": named}, indent=2).encode())
    return named
