"""Why is a few-shot calibration far from the per-wire model? (issue 16): per wire, side by side,

- the recordings' coverage: strain range [%] of each 60 s recording beside the test log's;
- the ceiling of the calibration's parameterization: the constants fitted on the wire's whole training log;
- the fit settings: the stage's (``calibrate.few_shot``) and others given on the command line;
- zero-shot (no fit).

    python scripts/few_shot_diagnosis.py [SECONDS] [WIRES] [KEY=VALUE ...]
    python scripts/few_shot_diagnosis.py 60 type1,flexinol_100um calibrate.few_shot.steps=600

Needs the stage's shared model (models/calibrate/shared/<model>) and data/processed, data/interim; the
overrides are those of ``python pipelines/calibrate.py``. Prints one table: test RMSE [mm] per wire and variant.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import torch

from smasense.config import compose_config
from smasense.features.normalization import Normalization
from smasense.features.preprocess import load_spec
from smasense.nets.calibrate import (calibrate_on, processed_dir, record_calibration, run_card_ambient_C, score,
                                     scoring_subset, shared_dir, wire_card)
from smasense.nets.shared import load_shared, load_wire_split


def main(argv: list[str]) -> None:
    seconds = float(argv[0]) if argv else 60.0
    cfg = compose_config("calibrate", [a for a in argv[2:] if "=" in a] + ["tracking.enabled=false"])
    wires = argv[1].split(",") if len(argv) > 1 else list(cfg.calibrate.shared_wires) + list(cfg.calibrate.validation_wires) + list(cfg.calibrate.blind_wires)
    torch.set_num_threads(1)
    net, card = load_shared(shared_dir(cfg))
    norm = Normalization.from_dict(card["normalization"])
    c = cfg.calibrate
    print(f"| wire | test strain range [%] | recording strain range [%] | zero-shot | few-shot {seconds:g} s "
          f"| random log {seconds:g} s | whole training log (ceiling) | fit s |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for w in wires:
        d = processed_dir(cfg, w)
        wc = wire_card(cfg, w, run_card_ambient_C(Path(cfg.paths.interim) / w))
        test = scoring_subset(load_wire_split(d, wc, "test", str(c.normalization)), int(c.score_stride))
        train = load_wire_split(d, wc, "train", str(c.normalization))
        rec = record_calibration(cfg, w, seconds, load_spec(d), wc)
        t0 = time.perf_counter()
        few = score(net, calibrate_on(net, norm, rec, c), test, norm)
        fit_s = time.perf_counter() - t0
        rnd = score(net, calibrate_on(net, norm, train.first_seconds(seconds, 1000.0), c), test, norm)
        ceiling = score(net, calibrate_on(net, norm, train, c), test, norm)
        print(f"| {w} | {np.ptp(test.strain[test.ends]):.2f} | {np.ptp(rec.strain[rec.ends]):.2f} "
              f"| {score(net, None, test, norm):.4f} | {few:.4f} | {rnd:.4f} | {ceiling:.4f} | {fit_s:.1f} |",
              flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
