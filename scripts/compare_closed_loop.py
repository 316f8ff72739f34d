"""Before/after table of two closed-loop reports on the runs they share (type 1, self-sensing rows).

    python scripts/compare_closed_loop.py reports/closed_loop.json reports/closed_loop_reduced.json

Prints, per run of AFTER that BEFORE also has: laser RMSE, self-sensing RMSE, their ratio, the estimate RMSE,
the monitor's recall and false alarms, and the wire's peak temperature against its limit; then the monitor
pooled over those runs in both reports (the definitions of ``smasense.control.monitor.detector_summary``).
"""

from __future__ import annotations

import argparse
import json

from smasense.control.monitor import detector_summary


def runs_by_key(path: str, wire: str) -> dict[tuple, dict]:
    rows = json.load(open(path))["runs"]
    return {(r["scenario"], r["controller"], r["gains"], r["feedback"]): r for r in rows if r["wire"] == wire}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("before")
    ap.add_argument("after")
    ap.add_argument("--wire", default="type1")
    args = ap.parse_args()
    before, after = runs_by_key(args.before, args.wire), runs_by_key(args.after, args.wire)
    shared = [k for k in after if k[3] == "self_sensing" and k in before and k[:3] + ("laser",) in before]
    print("| scenario | controller | gains | laser RMSE [mm] | self-sensing RMSE before -> after | ratio | "
          "estimate RMSE | recall | false alarms % | max T [C] (limit) |")
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|")
    for k in shared:
        b, a = before[k], after[k]
        lb, la = before[k[:3] + ("laser",)]["rmse_mm"], after[k[:3] + ("laser",)]["rmse_mm"]
        print(f"| {' | '.join(k[:3])} | {la:.4f} | {b['rmse_mm']:.4f} -> {a['rmse_mm']:.4f} | "
              f"{b['rmse_mm'] / lb:.2f} -> {a['rmse_mm'] / la:.2f} | "
              f"{b['estimate_rmse_mm']:.4f} -> {a['estimate_rmse_mm']:.4f} | "
              f"{b['monitor_recall']:.2f} -> {a['monitor_recall']:.2f} | "
              f"{100 * b['monitor_false_alarm_rate']:.1f} -> {100 * a['monitor_false_alarm_rate']:.1f} | "
              f"{a['max_temperature_C']:.1f} ({a['temperature_limit_C']:.0f}) |")
    for name, rows in (("before", before), ("after", after)):
        pooled = detector_summary([rows[k]["monitor_counts"] for k in shared])
        print(f"pooled {name} over {pooled['runs']} runs: recall {pooled['monitor_recall']:.3f}, "
              f"false alarms {100 * pooled['monitor_false_alarm_rate']:.2f} % of {pooled['ticks']} ticks")


if __name__ == "__main__":
    main()
