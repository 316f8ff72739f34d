"""The closed-loop effect of the NN inverse's fit: laser-feedback paper_multisine on type 1 (profile full) for
PI + feedforward and the sliding-mode controller, with the old fit (300 fixed Adam steps on all samples) and the
current one (early stopping, D >= 0.1 mm), side by side in one run. The cubic feedforward's fit is unchanged.

Usage: PYTHONPATH=src python scripts/closed_loop_inverse_effect.py [processed_dir] [seed|tuned] [Hydra overrides]
(tuned: the committed tuned gains, closedloop.tuned_gains_file, which were tuned with the old fit)
"""

from __future__ import annotations

import sys

import numpy as np

from smasense.config import compose_config
from smasense.control import stage
from smasense.control.controllers import train_inverse_model
from smasense.rig.params import rig_from_config


def main() -> None:
    processed = sys.argv[1] if len(sys.argv) > 1 else "/work/main/data/processed"
    gains = sys.argv[2] if len(sys.argv) > 2 else "seed"
    cfg = compose_config("closedloop", ["profile=full", f"paths.processed={processed}", *sys.argv[3:]])
    tuned = stage.load_tuned_gains(cfg) if gains == "tuned" else None
    rig0 = rig_from_config(cfg.rig)
    ctx = stage.load_wire(cfg, "type1", rig0, None)  # laser only: no C estimator
    i_char, d_char = ctx.characterization
    hidden = tuple(cfg.controllers.sliding_mode_nn.hidden)
    fits = {"old NN inverse (300 steps, all D)": train_inverse_model(i_char, d_char, hidden, max_steps=300,
                                                                     patience=10**9, d_min_mm=-np.inf),
            "new NN inverse (early stop, D>=0.1)": train_inverse_model(i_char, d_char, hidden)}
    for name, net in fits.items():
        ctx.fitted[("nn_inverse", hidden)] = net
        for controller in ("pi_feedforward", "sliding_mode_nn"):
            job = stage.Job("type1", "paper_multisine", controller, "laser", gains)
            out, setting = stage.simulate_job(cfg, ctx, rig0, job, tuned)
            row = stage.score_run(job, out, setting, float(cfg.closedloop.warmup_s))
            print(f"{name:38s} {controller:16s} {gains} gains, laser paper_multisine RMSE {row['rmse_mm']:.4f} mm")


if __name__ == "__main__":
    main()
