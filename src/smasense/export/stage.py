"""The ``export`` stage: every trained model to ONNX and dependency-free C, with parity and MCU profiling.

Per model (``models/<wire>/<arch>/``) into ``models/exports/<wire>/<arch>/``:

1. ONNX with the normalization inside (``model.onnx``, the graph the training exported and ``onnx.checker``
   passed), onnxruntime against the saved weights in torch on every test window (``export.tolerance_mm``), logged with ``mlflow.onnx`` once every check below passed
   (the chosen model of each wire, ``export.register``, then becomes a registered version with the alias
   ``champion``: a model that fails a check never does);
2. C99 (``c/sma_<arch>.{c,h}``) built with ``-std=c99 -Wall -Wextra -Werror``; the network against
   onnxruntime on every test window (<= 1e-4 mm); the streaming API over the whole raw test log against
   the Python pipeline (<= 1e-3 mm); edge inputs never give NaN or Inf;
3. with ``arm-none-eabi-gcc`` and unicorn: executed Cortex-M7 instructions per inference and per tick,
   their estimated cycles as a low-high bracket (``profiling.m7_cycles``), flash and RAM, beside ``emx-onnx-cgen``'s C of the same ONNX at the same flags
   (``reports/mcu_profile.json``, which fills Table 1's embedded column).
"""

from __future__ import annotations

import json
import logging
import tempfile
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import torch
from omegaconf import DictConfig, OmegaConf

from smasense.config import stage_params
from smasense import targets
from smasense.errors import SmasenseError
from smasense.export.c_build import HostModel, compile_shared
from smasense.export.c_codegen import generate_c
from smasense.export.onnx_export import NormalizedNet, onnx_session
from smasense.features.normalization import Normalization
from smasense.features.preprocess import FeatureSettings, features_from_signals
from smasense.features.windows import WindowSpec, gather, valid_window_ends
from smasense.logs.ingest import read_interim
from smasense.util.io import atomic_write_bytes
from smasense.util.parallel import map_jobs
from smasense.nets.train import load_net
from smasense.profiling import cortex_m7

log = logging.getLogger(__name__)

CHAMPION_ALIAS = "champion"  # the registry alias of the version that passed its checks last

EDGE_INPUTS = {  # (v_V, i_mA) held for 2000 ticks after a normal start
    "zero current": (0.0, 0.0), "negative current": (5.0, -40.0), "NaN voltage": (float("nan"), 50.0),
    "NaN current": (5.0, float("nan")), "infinite voltage": (float("inf"), 50.0), "huge values": (1e30, 1e30),
    "tiny current": (1e-3, 1e-6),
}


def test_runs(interim_wire: Path) -> list:
    """The interim tables of the wire's test runs; an error naming the folder if it has none."""
    tables = [table for table, run_card in map(read_interim, sorted(interim_wire.glob("*.parquet")))
              if run_card["split"] == "test"]
    if not tables:
        raise SmasenseError(f"{interim_wire}: no test run (a run card with split 'test'): the C streaming API is "
                            "checked and profiled on the raw test log; simulate the wire with a test run")
    return tables


def test_windows(processed_wire: Path, inputs: list[str], window: WindowSpec) -> np.ndarray:
    """Every test window in physical units, ``(n, window, inputs)`` float32."""
    table = pq.read_table(processed_wire / "test.parquet", columns=[*inputs, "window_end"])
    x = np.stack([table.column(c).to_numpy() for c in inputs], axis=1)
    ends = np.flatnonzero(table.column("window_end").to_numpy(zero_copy_only=False))
    return gather(x, ends, window).astype(np.float32)


def python_stream_reference(v: np.ndarray, i: np.ndarray, segment: np.ndarray, settings: FeatureSettings,
                            model: torch.nn.Module, inputs: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """The Python pipeline on a raw log: features, windows at their valid ends, the network (torch)."""
    feats = features_from_signals(v, i, segment, settings)
    x = np.stack([feats[c] for c in inputs], axis=1)
    usable = np.all(np.isfinite(x), axis=1)
    ends = valid_window_ends(segment, usable, settings.window, warmup_samples=settings.filter_window_samples)
    with torch.inference_mode():
        pred = model(torch.from_numpy(gather(x, ends, settings.window).astype(np.float32))).numpy()
    return ends, pred


def c_stream(host: HostModel, v: np.ndarray, i: np.ndarray, segment: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The C streaming API over a raw log, restarted at each segment (a gap is a restart on the MCU)."""
    out, ready = np.empty(len(v), np.float32), np.empty(len(v), bool)
    cuts = [0, *(np.flatnonzero(np.diff(segment)) + 1).tolist(), len(v)]
    for a, b in zip(cuts[:-1], cuts[1:]):
        host.reset()
        out[a:b], ready[a:b] = host.stream(v[a:b], i[a:b])
    return out, ready


def edge_input_outputs(host: HostModel, v_ok: float, i_ok: float) -> dict[str, float]:
    """The largest |output| after each kind of bad input; must be finite."""
    result = {}
    for name, (v, i) in EDGE_INPUTS.items():
        host.reset()
        host.stream(np.full(1500, v_ok), np.full(1500, i_ok))
        out, _ = host.stream(np.full(2000, v), np.full(2000, i))
        result[name] = float(np.max(np.abs(out))) if np.all(np.isfinite(out)) else float("nan")
    return result


def export_model(model_dir: Path, out_dir: Path, processed_wire: Path, interim_wire: Path, cfg: DictConfig,
                 mlf=None) -> dict:
    """One model exported, checked and (with ``mlf``) logged; SmasenseError if a check failed."""
    return publish(check_model(model_dir, out_dir, processed_wire, interim_wire, cfg), mlf, cfg)


def trained_onnx(model_dir: Path, out_dir: Path) -> Path:
    """The ONNX graph the training wrote beside the weights (``nets.train.export_and_time``: the same
    ``export_onnx`` of the same network), copied to ``out_dir``: exporting it again would cost seconds per model
    (dynamo) for the same file, and the parity checks below judge it against the saved weights either way."""
    source = model_dir / "model.onnx"
    if not source.is_file():
        raise SmasenseError(f"{model_dir}: no model.onnx beside the weights (train the model with "
                            "pipelines/train.py or the sweep, which write it)")
    out_dir.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out_dir / "model.onnx", source.read_bytes())
    return out_dir / "model.onnx"


def check_model(model_dir: Path, out_dir: Path, processed_wire: Path, interim_wire: Path, cfg: DictConfig) -> dict:
    """ONNX and C of one model with every parity and edge-input check (no MLflow: the work of a parallel job);
    ``{"result": the report's row, "example": (windows, outputs) for the signature, "card", "c_dir", "onnx"}``."""
    net, card = load_net(model_dir)
    arch = card["architecture"]
    inputs = arch["inputs"]
    norm = Normalization.from_dict(card["normalization"])
    window = WindowSpec(card["window"]["n_samples"], card["window"]["lag_samples"])
    wrapped = NormalizedNet(net, norm).eval()
    tol = cfg.export.tolerance_mm
    result: dict = {"wire": card["wire"], "model": card["name"]}

    onnx_path = trained_onnx(model_dir, out_dir)
    windows = test_windows(processed_wire, inputs, window)
    ort = onnx_session(onnx_path)
    ort_out = np.concatenate([ort.run(None, {"window": windows[k:k + 65536]})[0]
                              for k in range(0, len(windows), 65536)])
    with torch.inference_mode():
        torch_out = wrapped(torch.from_numpy(windows)).numpy()
    result["onnx_vs_torch_max_abs_mm"] = float(np.max(np.abs(ort_out - torch_out)))
    result["test_windows"] = int(len(windows))

    prefix = f"sma_{card['name']}"
    files = generate_c(net, card, prefix)
    c_dir = out_dir / "c"
    for name, text in files.items():
        atomic_write_bytes(c_dir / name, text.encode())
    with tempfile.TemporaryDirectory() as tmp:
        host = HostModel(compile_shared(c_dir / f"{prefix}.c", Path(tmp) / f"{prefix}.so"), prefix,
                         window.n_samples, len(inputs))
        result["c_build"] = "gcc -std=c99 -Wall -Wextra -Werror -pedantic: ok"
        result["c_net_vs_onnxruntime_max_abs_mm"] = float(np.max(np.abs(host.net(windows) - ort_out)))
        settings = FeatureSettings.from_config(OmegaConf.create({
            "sample_rate_Hz": card["sample_rate_Hz"], "filter": {"window_samples": card["filter"]["window_samples"],
                                                                  "sigma_samples": card["filter"]["sigma_samples"]},
            "window": card["window"], "low_current": card["low_current"]}))
        worst, ticks = 0.0, 0
        for table in test_runs(interim_wire):
            v, i, seg = (table.column(c).to_numpy() for c in ("v_V", "i_mA", "segment"))
            ends, ref = python_stream_reference(v, i, seg, settings, wrapped, inputs)
            out, ready = c_stream(host, v, i, seg)
            if not np.all(ready[ends]):
                raise SmasenseError(f"{prefix}: the C stream is not ready where the Python pipeline has windows")
            worst = max(worst, float(np.max(np.abs(out[ends] - ref))) if len(ends) else 0.0)
            ticks += len(v)
            v_ok, i_ok = float(np.median(v)), float(np.median(i))
        if not ticks:  # the streaming parity and the edge inputs need a test log
            raise SmasenseError(f"{interim_wire}: no test run (split 'test') to check {prefix}'s C stream against "
                                "the Python pipeline (ingest the wire's test log)")
        result["c_stream_vs_python_max_abs_mm"] = worst
        result["c_stream_ticks_compared"] = ticks
        result["edge_inputs_max_abs_output_mm"] = edge_input_outputs(host, v_ok, i_ok)
    checks = {
        "onnx_parity": result["onnx_vs_torch_max_abs_mm"] <= tol.onnx_vs_torch,
        "c_net_parity": result["c_net_vs_onnxruntime_max_abs_mm"] <= tol.c_net_vs_onnxruntime,
        "c_stream_parity": result["c_stream_vs_python_max_abs_mm"] <= tol.c_stream_vs_python,
        "edge_inputs_finite": all(np.isfinite(x) for x in result["edge_inputs_max_abs_output_mm"].values()),
    }
    result["checks"] = checks
    return {"result": result, "example": (windows[:4], ort_out[:4]), "card": card, "c_dir": c_dir,
            "onnx": onnx_path, "model_dir": model_dir}


def publish(checked: dict, mlf, cfg: DictConfig) -> dict:
    """Log a checked model's figures and C (a failed model's too: they show why), stop on a failed check, and
    log the ONNX model (registered as the wire's champion when chosen); returns the report's row."""
    result, card, checks = checked["result"], checked["card"], checked["result"]["checks"]
    if mlf:
        mlf.log_metrics({f"{card['wire']}.{card['name']}.{k}": v for k, v in result.items()
                         if isinstance(v, float)})
        mlf.log_artifacts(str(checked["c_dir"]), artifact_path=f"c/{card['wire']}/{card['name']}")
    if not all(checks.values()):
        raise SmasenseError(f"{checked['model_dir']}: export checks failed: {checks} ({result})")
    if mlf:
        import onnx
        from mlflow.models import infer_signature

        # the requirements of an ONNX graph are the flavor's (onnx, onnxruntime): given, MLflow need not
        # infer them by loading the model in a subprocess (seconds per model)
        info = mlf.onnx.log_model(onnx.load(str(checked["onnx"])), name=f"{card['wire']}-{card['name']}",
                                  onnx_execution_providers=["CPUExecutionProvider"],
                                  pip_requirements=mlf.onnx.get_default_pip_requirements(),
                                  signature=infer_signature(*checked["example"]))
        if card["name"] in cfg.export.register:  # the chosen model of each wire
            result["registered_model"] = register_champion(mlf, info.model_uri, card)
    return result


def export_job(model_dir: Path, out_dir: Path, processed_wire: Path, interim_wire: Path, cfg: DictConfig,
               profile: bool) -> dict:
    """A parallel job: one model checked and, if it passed and ``profile``, profiled on the Cortex-M7."""
    checked = check_model(model_dir, out_dir, processed_wire, interim_wire, cfg)
    passed = all(checked["result"]["checks"].values())
    checked["profile"] = profile_model(out_dir, model_dir, processed_wire, interim_wire, cfg) if passed and profile \
        else None
    return checked


def register_champion(mlf, model_uri: str, card: dict) -> dict:
    """Register ``model_uri`` as a new version of ``smasense-<wire>-<model>`` and point the alias ``champion``
    at it. Called only after the model's parity checks passed: a failed model never becomes a version."""
    version = mlf.register_model(model_uri, f"smasense-{card['wire']}-{card['name']}")
    mlf.MlflowClient().set_registered_model_alias(version.name, CHAMPION_ALIAS, version.version)
    return {"name": version.name, "version": int(version.version), "alias": CHAMPION_ALIAS}


def profile_model(out_dir: Path, model_dir: Path, processed_wire: Path, interim_wire: Path, cfg: DictConfig) -> dict:
    card = json.loads((model_dir / "model_card.json").read_text())
    window = WindowSpec(card["window"]["n_samples"], card["window"]["lag_samples"])
    windows = test_windows(processed_wire, card["architecture"]["inputs"], window)
    probe = windows[len(windows) // 2]
    table = test_runs(interim_wire)[0]
    n = int(cfg.export.mcu.warmup_ticks)
    v, i = table.column("v_V").to_numpy()[:n], table.column("i_mA").to_numpy()[:n]
    prefix = f"sma_{card['name']}"
    with tempfile.TemporaryDirectory() as tmp:
        ours = cortex_m7.profile_generated(out_dir / "c", prefix, probe, v, i, Path(tmp))
        emx = cortex_m7.profile_emx(out_dir / "model.onnx", probe[None], Path(tmp)) if cfg.export.mcu.emx else None
    ours["time_ms_at_200MHz"] = cycles_to_ms(ours["cycles_per_inference"])
    ours["tick_time_ms_at_200MHz"] = cycles_to_ms(ours["cycles_per_tick"])
    return {"smasense": ours, "emx_onnx_cgen": emx}


def cycles_to_ms(cycles: dict[str, int]) -> dict[str, float]:
    """An estimated cycle bracket as milliseconds at the STM32H743's 200 MHz."""
    return {bound: n / cortex_m7.CPU_HZ * 1e3 for bound, n in cycles.items()}


def markdown(results: list[dict], mcu: dict) -> str:
    lines = ["# Export: ONNX and C parity, embedded profile", "",
             "| wire | model | test windows | ONNX vs torch [mm] | C net vs onnxruntime [mm] | C stream vs Python [mm] "
             "| edge inputs finite |", "|---|---|---:|---:|---:|---:|---|"]
    for r in results:
        lines.append(f"| {r['wire']} | {r['model'].upper()} | {r['test_windows']} | {r['onnx_vs_torch_max_abs_mm']:.2e} | "
                     f"{r['c_net_vs_onnxruntime_max_abs_mm']:.2e} | {r['c_stream_vs_python_max_abs_mm']:.2e} | "
                     f"{'yes' if r['checks']['edge_inputs_finite'] else 'NO'} |")
    lines += ["", "Targets: ONNX <= 1e-5 mm, C network <= 1e-4 mm, C streaming <= 1e-3 mm; never NaN or Inf.", ""]
    if not mcu.get("available"):
        lines.append(f"Cortex-M7 profile not run: {mcu.get('reason')}")
        return "\n".join(lines) + "\n"
    lines += [f"## Emulated Cortex-M7 ({' '.join(mcu['flags'])})", "",
              "| wire | model | instructions / inference | est. cycles / inference | emx-onnx-cgen instructions "
              "| emx est. cycles | instructions / tick | est. cycles / tick | est. time at 200 MHz [ms] | flash [B] "
              "| RAM [B] | paper [ms] |", "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for key, m in sorted(mcu["models"].items()):
        ours, emx = m["smasense"], m.get("emx_onnx_cgen") or {}
        ms = ours["time_ms_at_200MHz"]
        lines.append(f"| {m['wire']} | {m['model'].upper()} | {ours['instructions_per_inference']} | "
                     f"{bracket_text(ours['cycles_per_inference'])} | {emx.get('instructions_per_inference', '-')} | "
                     f"{bracket_text(emx['cycles_per_inference']) if emx else '-'} | {ours['instructions_per_tick']} | "
                     f"{bracket_text(ours['cycles_per_tick'])} | {ms['low']:.4f}-{ms['high']:.4f} | "
                     f"{ours['flash_bytes']} | {ours['ram_bytes']} | "
                     f"{m.get('paper_ms') if m.get('paper_ms') is not None else '-'} |")
    lines += ["", f"Targets: NN10 <= {targets.M7_MAX_INSTRUCTIONS_PER_INFERENCE:,} instructions per inference and "
              f"fewer than emx-onnx-cgen; a full streaming tick <= {targets.M7_MAX_INSTRUCTIONS_PER_TICK:,}. Cycles are an **estimate**, a low-high bracket from a cost model applied to the "
              "executed instruction stream (issue slots, result latencies and dependency stalls, VDIV.F32 14-16 "
              "cycles, branches; `smasense.profiling.m7_cycles` cites the source of each figure); instructions / "
              "200 MHz would be a lower bound, not a time."]
    return "\n".join(lines) + "\n"


def bracket_text(cycles: dict[str, int]) -> str:
    return f"{cycles['low']}-{cycles['high']}"


def run_stage(cfg: DictConfig) -> dict:
    from smasense.tracking.mlflow_utils import stage_run

    models_root, out_root = Path(cfg.paths.models), Path(cfg.paths.models) / "exports"
    processed, interim, reports = Path(cfg.paths.processed), Path(cfg.paths.interim), Path(cfg.paths.reports)
    # every configured wire's folder under models/: not exports/, nor the calibrate and aggregate stages' own
    # models (the shared model there has a model card too, and no wire of that name)
    wires = list(cfg.export.wires) if cfg.export.wires else \
        sorted(p.name for p in models_root.iterdir() if p.is_dir() and p.name in cfg.wires)
    jobs = [(w, d) for w in wires for d in sorted((models_root / w).glob("*/model_card.json"))]
    jobs = [(w, c.parent) for w, c in jobs if not cfg.export.models or c.parent.name in cfg.export.models]
    if not jobs:
        raise SmasenseError(f"{models_root}: no trained models to export (run the sweep first)")
    mcu_on = cfg.export.mcu.enabled
    available = cortex_m7.toolchain_available()
    if mcu_on is True and not available:
        raise SmasenseError(cortex_m7.missing_toolchain_message())
    results, mcu = [], {"available": bool(mcu_on and available), "flags": [*cortex_m7.CPU_FLAGS, *cortex_m7.OPT_FLAGS],
                        "models": {}}
    if not mcu["available"]:
        mcu["reason"] = "disabled (export.mcu.enabled=false)" if not mcu_on else cortex_m7.missing_toolchain_message()
    with stage_run(cfg.tracking, run_name="export", params=stage_params(cfg),
                   tags={"stage": "export", "wire": ",".join(wires),
                         "architecture": ",".join(sorted({d.name for _, d in jobs}))}) as mlf:
        # the models are independent: checked and profiled side by side on the cores; logged here, in order
        checked = map_jobs(export_job, [
            (model_dir, out_root / wire / model_dir.name, processed / wire, interim / wire, cfg,
             mcu["available"] and (not cfg.export.mcu.models or model_dir.name in cfg.export.mcu.models))
            for wire, model_dir in jobs], int(cfg.export.n_jobs), progress="export")
        for (wire, model_dir), one in zip(jobs, checked):
            results.append(publish(one, mlf, cfg))
            prof = one["profile"]
            if prof is not None:
                paper = (json.loads((model_dir / "model_card.json").read_text()).get("paper") or {})
                mcu["models"][f"{wire}/{model_dir.name}"] = {"wire": wire, "model": model_dir.name,
                                                             "paper_ms": paper.get("execution_time_ms"), **prof,
                                                             "time_ms_at_200MHz": prof["smasense"]["time_ms_at_200MHz"]}
                if mlf:
                    mlf.log_metrics({f"{wire}.{model_dir.name}.m7_instructions_per_inference":
                                     prof["smasense"]["instructions_per_inference"],
                                     f"{wire}.{model_dir.name}.m7_instructions_per_tick":
                                     prof["smasense"]["instructions_per_tick"],
                                     **{f"{wire}.{model_dir.name}.m7_cycles_per_inference_{bound}": n
                                        for bound, n in prof["smasense"]["cycles_per_inference"].items()}})
        report = {"models": results}
        atomic_write_bytes(reports / "export.json", json.dumps(report, indent=2).encode())
        atomic_write_bytes(reports / "mcu_profile.json", json.dumps(mcu, indent=2).encode())
        atomic_write_bytes(reports / "export.md", markdown(results, mcu).encode())
        if mlf:
            for name in ("export.json", "mcu_profile.json", "export.md"):
                mlf.log_artifact(str(reports / name))
    return {"export": report, "mcu": mcu}
