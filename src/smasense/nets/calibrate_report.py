"""What the ``calibrate`` stage reports: figures, targets, the embedded cost and ``reports/calibrate.md``."""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
from matplotlib.ticker import NullFormatter
from omegaconf import DictConfig

from smasense.errors import ConfigError
from smasense.features.wire_normalization import VARIANTS
from smasense.nets import baselines as bl
from smasense.plotting import plt, save_figure

VARIANT_LABELS = {"none": "none (R, P, D)", "R": "R / R_cold", "R+P": "R / R_cold, P / P_scale",
                  "R+D": "R / R_cold, D as strain", "R+P+D": "R / R_cold, P / P_scale, D as strain"}


def loops_figure(cfg: DictConfig, cards: dict, path: Path, seconds: float = 120.0) -> Path:
    """Raw and wire-normalized R-D and P-D loops of every wire, overlaid (first seconds of training)."""
    from smasense.nets.calibrate import processed_dir
    from smasense.nets.shared import load_wire_split

    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    for k, (wire, card) in enumerate(cards.items()):
        raw = load_wire_split(processed_dir(cfg, wire), card, "train", "none").first_seconds(seconds, 1000)
        norm = load_wire_split(processed_dir(cfg, wire), card, "train", "R+P+D").first_seconds(seconds, 1000)
        e = raw.ends[::20]
        style = {"lw": 0.6, "color": f"C{k}", "label": wire}
        axes[0, 0].plot(raw.x[e, 0], raw.d_mm[e], **style)
        axes[0, 1].plot(raw.x[e, 1], raw.d_mm[e], **style)
        axes[1, 0].plot(norm.x[e, 0], norm.strain[e], **style)
        axes[1, 1].plot(norm.x[e, 1], norm.strain[e], **style)
    for ax, (xl, yl) in zip(axes.ravel(), [("R [ohm]", "D [mm]"), ("P [W]", "D [mm]"), ("R / R_cold", "strain [%]"),
                                           ("P / P_scale", "strain [%]")]):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
    axes[0, 1].set_xscale("log")
    axes[1, 1].set_xscale("log")
    axes[0, 0].legend(fontsize=7)
    axes[0, 0].set_title("raw")
    axes[1, 0].set_title("wire-normalized (laser-free constants)")
    return save_figure(fig, path)


def learning_curve_figure(result: dict, path: Path) -> Path:
    wires = list(result["wires"])
    fig, axes = plt.subplots(1, len(wires), figsize=(3.3 * len(wires), 3.4), sharey=False, squeeze=False)
    for ax, w in zip(axes[0], wires):
        r = result["wires"][w]
        s = [row["seconds"] for row in r["curve"]]
        ax.plot(s, [row["calibration_excitation_rmse_mm"] for row in r["curve"]], "o-", label="few-shot, calibration excitation")
        ax.plot(s, [row["random_log_rmse_mm"] for row in r["curve"]], "s--", label="few-shot, random log")
        ax.plot(s, [row["compared_method_rmse_mm"] for row in r["curve"]], "x-", color="C6",
                label=f"{result['compared_method']}, calibration excitation")
        ax.plot(s, [row["calibration_excitation_baselines_rmse_mm"]["linear"] for row in r["curve"]], "^:",
                label="linear least squares")
        ax.plot(s, [row["calibration_excitation_baselines_rmse_mm"]["training_mean"] for row in r["curve"]], "v:",
                label="training mean")
        scratch = [(row["seconds"], row["scratch_rmse_mm"]) for row in r["curve"] if "scratch_rmse_mm" in row]
        if scratch:
            ax.plot(*zip(*scratch), "D", color="C5", label="per-wire NN10 from scratch, same seconds")
        ax.axhline(r["zero_shot_rmse_mm"], color="k", ls="--", lw=0.8, label="zero-shot")
        ax.axhline(r["reference_rmse_mm"], color="g", lw=1.0, label="per-wire NN10, full data")
        ax.axhline(1.5 * r["reference_rmse_mm"], color="g", ls=":", lw=0.8, label="target 1.5x")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xticks(s)
        ax.set_xticklabels([f"{x:g}" for x in s])
        ax.xaxis.set_minor_formatter(NullFormatter())  # the log axis' own labels (2x10^1) overlapped these
        ax.set_xlabel("calibration data [s]")
        ax.set_title(f"{w}{'' if r['role'] == 'training' else ' (' + r['role'] + ')'}", fontsize=9)
        ax.grid(alpha=0.3, which="both")
    axes[0, 0].set_ylabel("test RMSE [mm]")
    # one legend below the panels (inside the last one it hid that wire's curves)
    legend = {}   # label -> handle, over every panel (a series may be in some only)
    for ax in axes[0]:
        legend.update(zip(*reversed(ax.get_legend_handles_labels())))
    fig.legend(list(legend.values()), list(legend), loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=5,
               fontsize=8, frameon=False)
    return save_figure(fig, path)


def figures(cfg: DictConfig, result: dict, cards: dict, out: Path) -> dict[str, str]:
    return {"loops": str(loops_figure(cfg, cards, out / "normalized_loops.png")),
            "learning_curves": str(learning_curve_figure(result, out / "learning_curves.png"))}


def embedded_cost(cfg: DictConfig, net, shared_card: dict, wire: str) -> dict:
    """Executed Cortex-M7 instructions of the shared model (per-wire constants as arguments) beside NN10's
    generated C of the same weights (constants in flash), in the same run."""
    from smasense.export.calibrated import PREFIX
    from smasense.export.c_codegen import generate_c
    from smasense.util.io import atomic_write_bytes
    from smasense.profiling import cortex_m7

    if not cortex_m7.toolchain_available():
        return {"available": False, "reason": cortex_m7.missing_toolchain_message()}
    c_dir = Path(cfg.paths.models) / "calibrate" / "exports" / wire / "c"
    interim = Path(cfg.paths.interim) / wire
    from smasense.nets.calibrate import test_logs

    v, i, _ = test_logs(interim)[0]
    n = int(cfg.export.mcu.warmup_ticks)
    mean = np.asarray(shared_card["normalization"]["mean"], np.float32)
    probe = np.repeat(mean[None, :], net.spec.window_samples, axis=0)
    wire_c = next(c_dir.glob(f"{PREFIX}_wire_*.c"))
    wire_name = wire_c.stem[len(PREFIX) + 6:]
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        ref_dir = work / "nn10"
        for name, text in generate_c(net, {**shared_card, "wire": "reference"}, "sma_nn10").items():
            atomic_write_bytes(ref_dir / name, text.encode())
        nn10 = cortex_m7.profile_generated(ref_dir, "sma_nn10", probe * 1.0, v[:n], i[:n], work)
        harness = work / "harness_shared.c"
        harness.write_text(f"""#include "{PREFIX}.h"
extern const {PREFIX}_wire_t {PREFIX}_wire_{wire_name};
static {PREFIX}_stream_t harness_state;
float harness_net(const float *w) {{ return {PREFIX}_net(&{PREFIX}_wire_{wire_name}, (const float (*)[{PREFIX.upper()}_INPUTS])w); }}
void harness_init(void) {{ {PREFIX}_stream_init(&harness_state, &{PREFIX}_wire_{wire_name}); }}
float harness_tick(float v, float i) {{ int ready; return {PREFIX}_stream_step(&harness_state, v, i, &ready); }}
""")
        elf = work / "shared.elf"
        sizes = cortex_m7.build_elf([c_dir / f"{PREFIX}.c", wire_c, harness], c_dir, elf,
                                    ["harness_net", "harness_init", "harness_tick"])
        emu = cortex_m7.Emulator(elf)
        emu.write_floats(cortex_m7.SCRATCH, probe)
        _, _, n_net = emu.call("harness_net", r=(cortex_m7.SCRATCH,))
        emu.call("harness_init", count=False)
        for vv, ii in zip(v[:n - 1], i[:n - 1]):
            emu.call("harness_tick", s=(float(vv), float(ii)), count=False)
        _, _, n_tick = emu.call("harness_tick", s=(float(v[n - 1]), float(i[n - 1])))
    shared = {"instructions_per_inference": n_net, "instructions_per_tick": n_tick, **sizes}
    return {"available": True, "wire": wire, "shared": shared,
            "nn10": {k: nn10[k] for k in ("instructions_per_inference", "instructions_per_tick", "flash_bytes", "ram_bytes")},
            "ratio_per_inference": n_net / nn10["instructions_per_inference"],
            "ratio_per_tick": n_tick / nn10["instructions_per_tick"]}


ROLES = ("training", "validation", "blind")
ROLE_LABELS = {"training": "training wires (in the shared training, scored)",
               "validation": "validation wires (held out; design choices were made after seeing their results)",
               "blind": "blind-test wires (held out; chosen and committed before any run scored them)"}
SAME_RMSE_REL = 1e-9   # few-shot and zero-shot "equal": the same network and constants, to rounding


# a learning curve's models: (the row's key prefix, the baselines it is judged beside, what the report calls it)
CURVE_MODELS = (("calibration_excitation", "calibration_excitation", "few-shot (calib.)"),
                ("compared_method", "calibration_excitation", None),   # None: result["compared_method"]
                ("random_log", "random_log", "few-shot on the random log"),
                ("scratch", "calibration_excitation", "from scratch"))


def add_verdicts(result: dict, b) -> list[tuple[str, str]]:
    """Every model of the learning curves beside the baselines fitted on its own seconds (the verdicts go into
    each row's ``verdicts``) and the calibrated exports' verdicts; ``(name, message)`` per failed fit, named
    ``calibrated_export`` for an export (in ``baselines.required``: it stops the stage), ``calibrate_curve``
    otherwise."""
    from smasense.nets.calibrate import (EXPORT_BASELINE_NAME, curve_failed_fit_message, export_failed_fit_message,
                                         few_shot_verdict)

    failed = []
    for w, r in result["wires"].items():
        for row in r["curve"]:
            row["verdicts"] = {}
            for key, base_key, label in CURVE_MODELS:
                if f"{key}_rmse_mm" not in row:
                    continue
                base = row[f"{base_key}_baselines_rmse_mm"]
                v = row["verdicts"][key] = few_shot_verdict(row[f"{key}_rmse_mm"], base, b)
                if not v["passed"]:
                    failed.append(("calibrate_curve", curve_failed_fit_message(
                        f"{label or result['compared_method']} on {w} ({row['seconds']:g} s)", row[f"{key}_rmse_mm"],
                        base, b)))
    for w, e in result.get("exports", {}).items():
        if "verdict" in e and not e["verdict"]["passed"]:
            failed.append((EXPORT_BASELINE_NAME, export_failed_fit_message(
                w, result["export_seconds"], e["test_rmse_mm"], e["baselines_rmse_mm"], b)))
    return failed


def _min_improvement(result: dict) -> float:
    """The verdicts' margin (the same for every verdict of the run)."""
    for r in result["wires"].values():
        for row in r["curve"]:
            for v in row.get("verdicts", {}).values():
                return float(v["min_improvement"])
    return float("nan")


def _judged(row: dict, key: str, spec: str = ".4f") -> str:
    """A learning-curve figure, marked where its model does not clearly beat its baselines."""
    v = row.get("verdicts", {}).get(key)
    return format(row[f"{key}_rmse_mm"], spec) + ("" if v is None or v["passed"] else " **FAILED FIT**")


def wire_roles(result: dict) -> dict[str, str]:
    """Each scored wire's role (``training``, ``validation``, ``blind``)."""
    return {w: r["role"] for w, r in result["wires"].items()}


def target_row(result: dict, wire: str, seconds: float) -> dict:
    """The learning curve's point at the target's ``seconds`` (not ``export_seconds``: the target is stated for
    a length of laser data, whatever the export is calibrated on)."""
    row = next((x for x in result["wires"][wire]["curve"] if x["seconds"] == seconds), None)
    if row is None:
        raise ConfigError(f"calibrate.targets.few_shot_seconds = {seconds:g} s is not a point of the learning curve "
                          f"(calibrate.curve_seconds: {', '.join(f'{s:g}' for s in result['curve_seconds'])})")
    return row


def few_shot_against_zero_shot(row: dict, zero_mm: float) -> dict:
    """Few-shot at the target seconds beside zero-shot: ``equal`` (the same estimate: with nothing but the
    output neuron fitted, the cross-validation kept the shared one), ``better`` or ``worse``."""
    few_mm = row["calibration_excitation_rmse_mm"]
    verdict = "equal" if abs(few_mm - zero_mm) <= SAME_RMSE_REL * zero_mm else "better" if few_mm < zero_mm else "worse"
    return {"ratio": few_mm / zero_mm, "verdict": verdict,
            "output_neuron_kept": row.get("calibration_excitation_output_ridge_strength", 0.0) is None}


def targets(result: dict, t: DictConfig) -> dict:
    """The targets of issue 16, per wire and judged for each role's group of wires."""
    seconds = float(t.few_shot_seconds)
    rows = {w: target_row(result, w, seconds) for w in result["wires"]}
    wires = result["wires"]
    few = {w: rows[w]["calibration_excitation_rmse_mm"] / r["reference_rmse_mm"] for w, r in wires.items()}
    compared = {w: rows[w]["compared_method_rmse_mm"] / r["reference_rmse_mm"] for w, r in wires.items()}
    # a model that does not beat the linear fit on the same data is a failed fit (DESIGN 10)
    linear = {w: rows[w]["calibration_excitation_rmse_mm"] / rows[w]["calibration_excitation_baselines_rmse_mm"]["linear"]
              for w in wires}
    scratch = {}  # the per-wire model from scratch on the same seconds: what the shared model must beat
    for w, r in wires.items():
        row = rows[w]
        if "scratch_rmse_mm" in row:
            scratch[w] = {"scratch_rmse_mm": row["scratch_rmse_mm"],
                          "scratch_ratio_to_reference": row["scratch_rmse_mm"] / r["reference_rmse_mm"],
                          "few_shot_ratio_to_scratch": row["calibration_excitation_rmse_mm"] / row["scratch_rmse_mm"],
                          # a scratch model that does not beat the linear fit on the same seconds is a failed fit
                          "scratch_ratio_to_linear": row["scratch_rmse_mm"]
                          / row["calibration_excitation_baselines_rmse_mm"]["linear"],
                          "verdict": row.get("verdicts", {}).get("scratch")}
    few_verdicts = {w: rows[w].get("verdicts", {}).get("calibration_excitation") for w in wires}
    roles = wire_roles(result)
    groups = {g: [w for w in wires if roles[w] == g] for g in ROLES}
    few_max, zero_max = float(t.few_shot_max_ratio), float(t.zero_shot_max_pct_of_stroke)
    few_by_role = {g: all(few[w] <= few_max for w in ws) for g, ws in groups.items() if ws}
    zero = {w: r["zero_shot_pct_of_stroke"] for w, r in wires.items() if roles[w] != "training"}
    zero_by_role = {g: all(zero[w] <= zero_max for w in groups[g]) for g in ("validation", "blind") if groups[g]}
    cost = result.get("embedded_cost") or {}
    return {
        "few_shot_seconds": seconds, "roles": groups,
        "few_shot_ratio_to_reference": few, "few_shot_max_ratio": few_max,
        "few_shot_met_by_role": few_by_role, "few_shot_met": all(few_by_role.values()),
        "compared_method_ratio_to_reference": compared,
        "few_shot_ratio_to_linear": linear, "scratch_same_seconds": scratch,
        # the verdict's bar, not < 1: "beats the line" means what a failed fit's verdict means
        "few_shot_verdicts": few_verdicts,
        "few_shot_beats_linear": all(v is not None and v["passed"] for v in few_verdicts.values()),
        "few_shot_against_zero_shot": {w: few_shot_against_zero_shot(rows[w], r["zero_shot_rmse_mm"])
                                       for w, r in wires.items()},
        "zero_shot_held_out_pct_of_stroke": zero, "zero_shot_max_pct": zero_max,
        "zero_shot_met_by_role": zero_by_role, "zero_shot_met": all(zero_by_role.values()),
        "cost_ratio": cost.get("ratio_per_inference"), "cost_max_ratio": float(t.cost_max_ratio),
        "cost_met": cost.get("ratio_per_inference") is not None and cost["ratio_per_inference"] <= float(t.cost_max_ratio),
    }


def _ratios(values: dict, wires: list[str], unit: str = "") -> str:
    return ", ".join(f"{w} {values[w]:.2f}{unit}" for w in wires)


def target_lines(result: dict) -> list[str]:
    """The Targets section: each target per group of wires (training, validation, blind), then where the
    few-shot calibration equals or loses to zero-shot, all from the numbers."""
    t, cost = result["targets"], result.get("embedded_cost") or {}
    secs, lines = t["few_shot_seconds"], []
    for g, wires in t["roles"].items():
        if not wires:
            continue
        lines.append(f"**{ROLE_LABELS[g]}**")
        lines.append("")
        met = t["few_shot_met_by_role"][g]
        lines.append(f"- few-shot ({secs:g} s) / per-wire NN10 (its test RMSE) <= {t['few_shot_max_ratio']:g}: "
                     f"{'met' if met else 'NOT met'} ({_ratios(t['few_shot_ratio_to_reference'], wires)})")
        lines.append(f"  - the same with {result['compared_method']} on the same recording: "
                     f"{_ratios(t['compared_method_ratio_to_reference'], wires)}")
        verdicts = t.get("few_shot_verdicts") or {}
        beats = all((verdicts.get(w) or {}).get("passed", False) for w in wires)
        bar = next((1.0 - v["min_improvement"] for v in verdicts.values() if v), float("nan"))
        lines.append(f"- few-shot ({secs:g} s) clearly beats the linear least squares on the same data (at most "
                     f"{bar:g} of it, the failed-fit bar): {'yes' if beats else 'NO, not on every wire'} "
                     f"({_ratios(t['few_shot_ratio_to_linear'], wires)})")
        if g in t["zero_shot_met_by_role"]:
            lines.append(f"- zero-shot <= {t['zero_shot_max_pct']:g} % of stroke: "
                         f"{'met' if t['zero_shot_met_by_role'][g] else 'NOT met'} "
                         f"({_ratios(t['zero_shot_held_out_pct_of_stroke'], wires, ' %')})")
        lines.append("")
    if cost.get("available"):
        lines.append(f"- embedded cost <= {t['cost_max_ratio']:g}x NN10 (instructions per inference, emulated Cortex-M7): "
                     f"{'met' if t['cost_met'] else 'NOT met'} ({cost['shared']['instructions_per_inference']} vs "
                     f"{cost['nn10']['instructions_per_inference']}: {cost['ratio_per_inference']:.3f}x; per tick "
                     f"{cost['shared']['instructions_per_tick']} vs {cost['nn10']['instructions_per_tick']}: "
                     f"{cost['ratio_per_tick']:.3f}x)")
    else:
        lines.append(f"- embedded cost: not measured ({cost.get('reason')})")
    lines += ["", f"### Few-shot ({secs:g} s) against zero-shot", ""]
    vs = t["few_shot_against_zero_shot"]
    for verdict, text in (("equal", "the same test RMSE as zero-shot"), ("worse", "WORSE than zero-shot"),
                          ("better", "better than zero-shot")):
        wires = [w for w, v in vs.items() if v["verdict"] == verdict]
        if not wires:
            lines.append(f"- {text}: no wire")
            continue
        why = {w: "the ridge cross-validation kept the shared output neuron" if vs[w]["output_neuron_kept"]
               else "the output neuron was refitted" for w in wires}
        lines.append(f"- {text}: " + ", ".join(
            f"{w} ({result['wires'][w]['role']}; few-shot / zero-shot {vs[w]['ratio']:.3f}; {why[w]})" for w in wires))
    return lines


def markdown(result: dict) -> str:
    t = result["targets"]
    lines = ["# Cross-wire calibration: one shared self-sensing model", ""]
    if result.get("failed_fits"):
        lines += ["> **WARNING: failed fits** (a model that does not clearly beat a trivial baseline fitted on the "
                  "same data):", ">"] + [f"> - {msg}" for msg in result["failed_fits"]] + [""]
    lines += [
             f"Shared {result['model'].upper()} trained on {', '.join(result['shared_wires'])}"
             + (f" and, for training only (not scored below), {', '.join(result['extra_training_wires'])}"
                if result["extra_training_wires"] else "")
             + f" in wire-normalized units ({VARIANT_LABELS[result['normalization']]}). Held out (never in its training "
             "or its input standardization, checked), in two groups judged apart below: "
             + "; ".join(f"{ROLE_LABELS[g]}: {', '.join(t['roles'][g]) or 'none'}" for g in ("validation", "blind"))
             + ".", "",
             "## Learning curves: test RMSE [mm] against seconds of laser data", "",
             "Few-shot fits the per-wire constants with the shared weights frozen (the output neuron's weights and "
             "bias in closed form: ridge regression on the hidden features, its strength by blocked cross-validation "
             "on the recording); *calib.*: on the calibration excitation (a major loop, sub-threshold heatings from "
             "the floor, heatings and coolings through the transformation at the wire's characterization rates), "
             f"*{result['compared_method']}*: the other method on the same recording, "
             "*random*: the first seconds of the random characterization log; baselines fitted on the same seconds "
             "(linear: least squares on the window's normalized R and P; mean: the training mean), scored on the "
             "same test windows: a model not at least "
             f"{100 * _min_improvement(result):g} % below the better of them is marked **FAILED FIT** (judged on "
             "test, where the curves are scored, not on `baselines.judge_split`: the few-shot fits choose nothing "
             "on val or test, and the scratch model early-stops on val). The random-log figures are judged beside "
             "the baselines fitted on the same seconds of the random log (in calibrate.json).", ""]
    secs = result["curve_seconds"]
    lines += ["| wire | role | stroke [mm] | per-wire NN10 | zero-shot | zero-shot [% stroke] | "
              + " | ".join(f"{s:g} s calib. / {result['compared_method']} / random / linear / mean" for s in secs) + " |",
              "|---|---|---:|---:|---:|---:|" + "---:|" * len(secs)]
    for w, r in result["wires"].items():
        cells = [f"{_judged(row, 'calibration_excitation')} / {_judged(row, 'compared_method')} / "
                 f"{_judged(row, 'random_log')} / "
                 f"{row['calibration_excitation_baselines_rmse_mm']['linear']:.3f} / "
                 f"{row['calibration_excitation_baselines_rmse_mm']['training_mean']:.3f}" for row in r["curve"]]
        lines.append(f"| {w} | {r['role']} | {r['stroke_mm']:.2f} | {r['reference_rmse_mm']:.4f} | "
                     f"{r['zero_shot_rmse_mm']:.4f} | {r['zero_shot_pct_of_stroke']:.2f} | " + " | ".join(cells) + " |")
    scratch = t.get("scratch_same_seconds") or {}
    if scratch:
        lines += ["", f"### The per-wire model from scratch on the same {t['few_shot_seconds']:g} s", "",
                  f"{result['model'].upper()} trained from scratch on the same seconds of the calibration excitation "
                  "(early stopping on the wire's validation log): what a lab without the shared model gets.", "",
                  "| wire | few-shot [mm] | from scratch [mm] | per-wire NN10, full data [mm] | few-shot / scratch | "
                  "scratch / full data | scratch / linear (same seconds) |", "|---|---:|---:|---:|---:|---:|---:|"]
        for w, v in scratch.items():
            r = result["wires"][w]
            lines.append(f"| {w} | {v['scratch_rmse_mm'] * v['few_shot_ratio_to_scratch']:.4f} | "
                         f"{v['scratch_rmse_mm']:.4f} | {r['reference_rmse_mm']:.4f} | "
                         f"{v['few_shot_ratio_to_scratch']:.2f} | {v['scratch_ratio_to_reference']:.2f} | "
                         f"{v['scratch_ratio_to_linear']:.2f}{' **FAILED FIT**' if v['verdict'] and not v['verdict']['passed'] else ''} |")
    refs = {w: r["reference_verdict"] for w, r in result["wires"].items() if "reference_verdict" in r}
    if refs:
        split = next(iter(refs.values()))["judged_on"]
        lines += ["", "### The per-wire references beside their baselines", "",
                  f"Each wire's per-wire {result['model'].upper()} on its full data (the targets' denominator), beside "
                  f"the baselines fitted on its training split, on {split}.", "",
                  f"| wire | {split} RMSE [mm] | constant [mm] | linear [mm] | model / linear |", "|---|---:|---:|---:|---:|"]
        for w, v in refs.items():
            lines.append(f"| {w} | {v['judged_rmse_mm']:.4f} | {v['baselines_rmse_mm']['constant']:.4f} | "
                         f"{v['baselines_rmse_mm']['linear']:.4f} | {v['vs_linear']:.2f} {bl.warn_mark(v['passed'])} |")
    lines += ["", "## What each normalization buys", "",
              "Leave-one-wire-out RMSE [% of stroke] of a 5-nearest-neighbour regression on the current sample's "
              "inputs, fitted on the other wires (no network): the smaller, the better the wires' maps coincide.", "",
              "| normalization | " + " | ".join(result["wires"]) + " |", "|---|" + "---:|" * len(result["wires"])]
    for v in VARIANTS:
        row = result["normalization_ablation_pct_of_stroke"][v]
        lines.append(f"| {VARIANT_LABELS[v]} | " + " | ".join(f"{row[w]:.1f}" for w in result["wires"]) + " |")
    lines += ["", "## Calibrated exports (" + f"{result['export_seconds']:g} s few-shot)", "",
              "The C files as shipped, compiled and read back: C net with `sma_shared_wire_<wire>.c`'s constants; "
              "C wire set at run time: `sma_shared_wire_set` from R_cold, P_scale, D_scale and "
              "`sma_shared_calibration_<wire>.c`.", "",
              "| wire | test RMSE [mm] | [% stroke] | model / linear (same seconds, test) | ONNX vs torch [mm] | "
              "C net vs onnxruntime [mm] | C wire set at run time vs onnxruntime [mm] | C stream vs Python [mm] | checks |",
              "|---|---:|---:|---:|---:|---:|---:|---:|---|"]
    for w, e in result["exports"].items():
        judged = (f"{e['verdict']['vs_linear']:.2f} {bl.warn_mark(e['verdict']['passed'])}" if "verdict" in e
                  else "- (zero-shot: no laser data)")
        if "not_exported" in e:   # a failed fit where calibrated_export is required: nothing was written
            lines.append(f"| {w} | {e['test_rmse_mm']:.4f} | {e['test_rmse_pct_of_stroke']:.2f} | {judged} | "
                         "not exported | | | | - |")
            continue
        lines.append(f"| {w} | {e['test_rmse_mm']:.4f} | {e['test_rmse_pct_of_stroke']:.2f} | {judged} | "
                     f"{e['onnx_vs_torch_max_abs_mm']:.1e} | "
                     f"{e['c_net_vs_onnxruntime_max_abs_mm']:.1e} | {e['c_wire_set_vs_onnxruntime_max_abs_mm']:.1e} | "
                     f"{e['c_stream_vs_python_max_abs_mm']:.1e} | "
                     f"{'pass' if all(e['checks'].values()) else 'FAIL'} |")
    cost = result.get("embedded_cost") or {}
    lines += ["", "## Targets", "", f"Judged at the learning curve's {t['few_shot_seconds']:g} s point "
              "(calibrate.targets.few_shot_seconds), for each group of wires apart.", ""]
    lines += target_lines(result)
    lines += ["", f"Shared training: {result['shared_training']['train_windows']} windows, "
              f"{result['shared_training']['epochs']} epochs (best {result['shared_training']['best_epoch']}).", ""]
    if result.get("stage_seconds"):
        lines += ["Stage time [s] (wall, this run): " + ", ".join(f"{k} {v:.0f}" for k, v in result["stage_seconds"].items()),
                  ""]
    lines += [
              "![normalized loops](figures/calibrate/normalized_loops.png)", "",
              "![learning curves](figures/calibrate/learning_curves.png)"]
    return "\n".join(lines) + "\n"
