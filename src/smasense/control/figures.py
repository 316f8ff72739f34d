"""Closed-loop figures (seed Fig. 11) and Table 2-style markdown."""

from __future__ import annotations

from pathlib import Path

from smasense.plotting import save_figure  # noqa: I001  (selects the headless backend)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from smasense.targets import SELF_SENSING_OVER_LASER_MAX  # noqa: E402


def tracking(out: dict, rate: float, path: Path, title: str, metrics: dict) -> Path:
    t = np.arange(len(out["target_mm"])) / rate
    fig, axes = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
    axes[0].plot(t, out["target_mm"], "k--", lw=1, label="target")
    axes[0].plot(t, out["true_mm"], lw=1, label="true displacement")
    if np.isfinite(out["estimate_mm"]).any():
        axes[0].plot(t, out["estimate_mm"], lw=0.7, alpha=0.7, label="self-sensing estimate")
    axes[0].set_ylabel("D [mm]")
    axes[0].legend(loc="upper right")
    axes[1].plot(t, (out["true_mm"] - out["target_mm"]) * 1e3, lw=0.6, color="C3")
    axes[1].set_ylabel("error [µm]")
    axes[2].plot(t, out["current_mA"], lw=0.6, color="C2")
    axes[2].set_ylabel("current [mA]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle(f"{title}: RMSE {metrics['rmse_mm']:.4f} mm, MAE {metrics['mae_mm']:.4f}, PE95 {metrics['pe95_mm']:.4f}")
    return save_figure(fig, path, dpi=100)


def markdown(result: dict, main_wire: str) -> str:
    runs = result["runs"]
    paper = result["paper_table2"]
    lines = ["# Closed-loop evaluation on the simulated rig", "",
             "Errors against the true displacement. Self-sensing: the exported C streaming NN10 fed with the "
             "measured v and i.", ""]
    pi = {(r["wire"], r["feedback"]): r for r in runs if r["scenario"] == "paper_multisine"
          and r["controller"] == "pi_feedforward" and r.get("gains", "seed") == "seed"}
    if (main_wire, "laser") in pi and (main_wire, "self_sensing") in pi:
        lines += ["## Table 2: PI + feedforward on the paper's random multi-sine target with holds", "",
                  "| wire | control strategy | RMSE [mm] | MAE [mm] | PE(95 %) [mm] | paper RMSE / MAE / PE95 [mm] |",
                  "|---|---|---:|---:|---:|---:|"]
        for (wire, fb), r in sorted(pi.items()):
            p = paper[fb] if wire == main_wire else None
            lines.append(f"| {wire} | {'laser sensor-based' if fb == 'laser' else 'self-sensing-based'} | "
                         f"{r['rmse_mm']:.4f} | {r['mae_mm']:.4f} | {r['pe95_mm']:.4f} | "
                         f"{' / '.join(f'{x:.4f}' for x in p) if p else '-'} |")
        ratio = pi[(main_wire, "self_sensing")]["rmse_mm"] / pi[(main_wire, "laser")]["rmse_mm"]
        paper_ss, paper_laser = paper["self_sensing"][0], paper["laser"][0]  # the RMSEs (smasense.targets)
        lines += ["", f"Self-sensing / laser RMSE on {main_wire}: **{ratio:.2f}** (target <= "
                  f"{SELF_SENSING_OVER_LASER_MAX:g}; paper {paper_ss:g} / {paper_laser:g} = "
                  f"{paper_ss / paper_laser:.2f}).", ""]
    mon = result.get("monitor")
    if mon and mon.get("runs"):
        lines += ["## Plausibility monitor as a detector", "",
                  f"Over {mon['runs']} self-sensing runs ({mon['ticks']} ticks): {mon['wrong_ticks']} ticks with "
                  f"|estimate - true| > 0.1 mm, {mon['detected_ticks']} of them flagged (recall "
                  f"{mon['monitor_recall']:.3f}); {mon['false_alarm_ticks']} flagged ticks with a fine estimate "
                  f"(false alarms {100 * mon['monitor_false_alarm_rate']:.2f} % of ticks).", ""]
    lines += ["## Every run", "", "| wire | scenario | controller | gains | feedback | RMSE | MAE | PE95 | estimate RMSE | "
              "static error | overshoot % | settling s | min I [mA] | max I [mA] | max T [C] | monitor recall | "
              "false alarms % | x real time |",
              "|---|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in runs:
        f = lambda k: "-" if r.get(k) is None or not np.isfinite(r.get(k)) else f"{r[k]:.4f}"  # noqa: E731
        fa = r.get("monitor_false_alarm_rate")
        lines.append(f"| {r['wire']} | {r['scenario']} | {r['controller']} | {r.get('gains', 'seed')} | {r['feedback']} | "
                     f"{f('rmse_mm')} | {f('mae_mm')} | {f('pe95_mm')} | {f('estimate_rmse_mm')} | {f('static_error_mm')} | "
                     f"{f('overshoot_pct')} | {f('settling_time_s')} | {r['min_current_mA']:.1f} | "
                     f"{r['max_current_mA']:.1f} | {r['max_temperature_C']:.1f} | {f('monitor_recall')} | "
                     f"{'-' if fa is None else f'{100 * fa:.2f}'} | {r['realtime_factor']:.0f} |")
    return "\n".join(lines) + "\n"
