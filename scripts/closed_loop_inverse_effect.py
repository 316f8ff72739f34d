"""The closed-loop effect of the inverse models: laser-feedback tracking RMSE [mm] (against the true displacement)
of PI + feedforward and the sliding-mode NN-inverse controller on one wire's scenario, with the models this code
fits. Run it once per code version to compare (the same seed, gains and target in both):

  PYTHONPATH=src python scripts/closed_loop_inverse_effect.py [processed_dir] [scale] [wire] [scenario]
  git archive <before> src | tar -x -C /tmp/before && PYTHONPATH=/tmp/before/src python scripts/closed_loop_inverse_effect.py ...

``scale``: closedloop.duration_scale (1.0: the full profile's); the seeds' gains (conf/controller/).
"""

from __future__ import annotations

import sys
import time

import smasense
from smasense.config import compose_config
from smasense.control import stage
from smasense.rig.params import rig_from_config


def main() -> None:
    processed = sys.argv[1] if len(sys.argv) > 1 else "/work/main/data/processed"
    scale = sys.argv[2] if len(sys.argv) > 2 else "1.0"
    wire = sys.argv[3] if len(sys.argv) > 3 else "type1"
    scenario = sys.argv[4] if len(sys.argv) > 4 else "paper_multisine"
    cfg = compose_config("closedloop", ["profile=full", f"paths.processed={processed}",
                                        f"closedloop.duration_scale={scale}"])
    rig0 = rig_from_config(cfg.rig)
    ctx = stage.load_wire(cfg, wire, rig0, None)  # laser only: no C estimator
    print(f"code {smasense.__file__}; {wire} {scenario}, duration_scale {scale}, seed gains, laser feedback")
    for controller in ("pi_feedforward", "sliding_mode_nn"):
        t0 = time.perf_counter()
        job = stage.Job(wire, scenario, controller, "laser", "seed")
        out, setting = stage.simulate_job(cfg, ctx, rig0, job, None)
        row = stage.score_run(job, out, setting, float(cfg.closedloop.warmup_s))
        print(f"  {controller:16s} RMSE {row['rmse_mm']:.4f} mm  MAE {row['mae_mm']:.4f} mm  "
              f"static error {row['static_error_mm']:.4f} mm  ({time.perf_counter() - t0:.0f} s with the fits)", flush=True)


if __name__ == "__main__":
    main()
