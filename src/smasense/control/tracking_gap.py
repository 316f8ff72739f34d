"""Why laser-feedback tracking differs from the paper's: one measurement per explanation.

The seed reports 0.0205 mm RMSE for its PI + feedforward with the laser on its paper_multisine target (Table 2);
the same controller with the seed's gains tracks the simulated wire worse. Each candidate explanation is measured
by changing one thing and rerunning the same laser-feedback run (``closedloop.tracking_gap.variants``):

- **gains**: the gains tuned for this plant (the tune stage) instead of the seed's, which are for its own rig;
- **sensor noise**: every noise source of the measurement chain off (ADC, front end, laser, current source);
- **actuation speed**: the same target played at a fraction of its speed (``time_stretch``): if the wire
  cannot follow the target's rate, a slower one tracks much better;
- **cooling**: no rerun (the wire's cooling is calibrated, changing it would break the calibration): the error
  of the reference run split by the target's direction; cooling-limited tracking concentrates its error on the
  falling target, where only convection moves the wire.

A variant closes the gap where its RMSE reaches the paper's. The table is generated into ``closed_loop.md`` and
``closed_loop.json`` (``tracking_gap``).
"""

from __future__ import annotations

import numpy as np
from omegaconf import DictConfig, OmegaConf, open_dict

from smasense.control.metrics import tracking_metrics
from smasense.errors import ConfigError
from smasense.targets import PAPER_TABLE2

VARIANT_KEYS = {"description", "gains", "scenario"}


def direction_rmse_mm(target_mm: np.ndarray, true_mm: np.ndarray, rate_Hz: float, window_s: float = 0.1) -> dict:
    """Tracking RMSE where the target rises, falls or holds (its slope over ``window_s``), and each part's share
    of the squared error; a part without ticks is NaN."""
    t = np.asarray(target_mm, float)
    e2 = (np.asarray(true_mm, float) - t) ** 2
    k = max(1, int(round(window_s * rate_Hz)))
    slope = np.zeros_like(t)
    slope[k:] = (t[k:] - t[:-k]) * rate_Hz / k
    still = np.abs(slope) < 1e-3 * (np.ptp(t) + 1e-12)  # below 0.1 % of the target's span per second
    parts = {"rising": (slope > 0) & ~still, "falling": (slope < 0) & ~still, "holding": still}
    total = float(e2.sum()) or 1.0
    return {name: {"rmse_mm": float(np.sqrt(e2[m].mean())) if m.any() else float("nan"),
                   "share_of_squared_error": float(e2[m].sum() / total), "ticks": int(m.sum())}
            for name, m in parts.items()}


def variant_job(cfg: DictConfig, name: str, variant: DictConfig):
    """The config and job of one variant: its scenario is the study's scenario with the variant's keys laid over
    (registered under ``<scenario>@<variant>``), its gain set the variant's (default: the seed's)."""
    from smasense.control.stage import Job

    g = cfg.closedloop.tracking_gap
    unknown = set(variant) - VARIANT_KEYS
    if unknown:
        raise ConfigError(f"closedloop.tracking_gap.variants.{name}: unknown keys {sorted(unknown)}; "
                          f"choices: {sorted(VARIANT_KEYS)}")
    view = cfg.copy()
    scenario = f"{g.scenario}@{name}"
    with open_dict(view):
        base = OmegaConf.create(OmegaConf.to_container(cfg.scenarios[g.scenario], resolve=True))  # not struct
        view.scenarios[scenario] = OmegaConf.merge(base, variant.get("scenario") or {})
    return view, Job(str(cfg.closedloop.main_wire), scenario, str(g.controller), "laser", str(variant.get("gains", "seed")))


def explain(cfg: DictConfig, ctx, rig0, tuned: dict | None) -> dict:
    """Run the reference (the seed's gains) and every variant with laser feedback on the main wire; returns the
    rows (RMSE, ratio to the reference and to the paper's, error by target direction) for the report."""
    from smasense.control.stage import simulate_job

    g = cfg.closedloop.tracking_gap
    if g.scenario not in cfg.scenarios:
        raise ConfigError(f"closedloop.tracking_gap.scenario '{g.scenario}' unknown; choices: {', '.join(cfg.scenarios)}")
    paper_mm = float(PAPER_TABLE2["laser"][0])
    variants = {"reference": OmegaConf.create({"description": "the seed's gains (as in Table 2)"}), **g.variants}
    rows, skipped = {}, {}
    for name, variant in variants.items():
        if variant.get("gains", "seed") == "tuned" and tuned is None:
            skipped[name] = "no tuned gains (closedloop.gain_sets without tuned)"
            continue
        view, job = variant_job(cfg, name, variant)
        out, setting = simulate_job(view, ctx, rig0, job, tuned)
        rmse = tracking_metrics(out["target_mm"], out["true_mm"])["rmse_mm"]
        rows[name] = {"description": str(variant.get("description", "")), "gains": job.gains, "rmse_mm": rmse,
                      "by_direction": direction_rmse_mm(out["target_mm"], out["true_mm"],
                                                        setting["rig"].sample_rate_Hz)}
    ref = rows["reference"]["rmse_mm"]
    for row in rows.values():
        row["vs_reference"] = row["rmse_mm"] / ref
        row["vs_paper"] = row["rmse_mm"] / paper_mm
        row["closes_gap"] = bool(row["rmse_mm"] <= paper_mm)
    return {"wire": str(cfg.closedloop.main_wire), "scenario": str(g.scenario), "controller": str(g.controller),
            "feedback": "laser", "paper_laser_rmse_mm": paper_mm, "variants": rows, "skipped": skipped}


def markdown(gap: dict) -> str:
    """The study as a Markdown section: one row per variant, then the reference's error by target direction."""
    paper = gap["paper_laser_rmse_mm"]
    lines = [f"## Why laser tracking differs from the paper's ({gap['controller']}, {gap['scenario']}, {gap['wire']})",
             "", f"One change per explanation, laser feedback (paper: {paper:.4f} mm; control/tracking_gap.py).", "",
             "| variant | what changes | RMSE (mm) | / reference | / paper | reaches the paper |",
             "|---|---|---:|---:|---:|---|"]
    for name, r in gap["variants"].items():
        lines.append(f"| {name} | {r['description']} | {r['rmse_mm']:.4f} | {r['vs_reference']:.2f} | "
                     f"{r['vs_paper']:.2f} | {'yes' if r['closes_gap'] else 'no'} |")
    lines += [f"| {name} | skipped: {why} | | | | |" for name, why in gap.get("skipped", {}).items()]
    lines += ["", "Error by the target's direction (cooling-limited tracking errs most on the falling target):", "",
              "| variant | rising RMSE (share) | falling RMSE (share) | holding RMSE (share) |", "|---|---:|---:|---:|"]
    for name in ("reference", *(n for n, r in gap["variants"].items() if r["gains"] != "seed")):
        d = gap["variants"][name]["by_direction"]
        lines.append(f"| {name} | " + " | ".join(f"{d[p]['rmse_mm']:.4f} ({d[p]['share_of_squared_error']:.0%})"
                                               for p in ("rising", "falling", "holding")) + " |")
    return "\n".join(lines) + "\n"
