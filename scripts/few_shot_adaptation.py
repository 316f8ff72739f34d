"""Which few-shot adaptation of the shared model? (issue 16): per wire and seconds of the calibration excitation,
the test RMSE of

- *ridge*: the output neuron in closed form only (the stage's default, ``calibrate.few_shot``);
- *gradient*: Adam on the input affine map, H1's bias shift and the output's affine map (the former method);
- *gradient + ridge*: both, the closed form after the gradient step;

divided by the per-wire NN10's test RMSE (from ``reports/calibrate.json``'s ``reference_rmse_mm``), beside
zero-shot, and each variant's fit time per calibration (same run, same core). Needs the stage's shared model (models/calibrate/shared/<model>), data/processed and data/interim.

    python scripts/few_shot_adaptation.py [WIRES] [KEY=VALUE ...]
    python scripts/few_shot_adaptation.py flexinol_100um,flexinol_50um_300mm calibrate.few_shot.ridge_folds=3
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import torch
from omegaconf import OmegaConf

from smasense.config import compose_config
from smasense.features.normalization import Normalization
from smasense.features.preprocess import load_spec
from smasense.nets.calibrate import (calibrate_on, processed_dir, record_calibration, run_card_ambient_C, score,
                                     scoring_subset, shared_dir, wire_card)
from smasense.nets.shared import load_shared, load_wire_split

VARIANTS = ("ridge", "gradient", "gradient + ridge")


def variant_config(c, name: str):
    """The calibrate section with the few-shot settings of one variant."""
    if name == "ridge":
        return c
    gradient = OmegaConf.merge(c.few_shot, {"steps": c.compared_few_shot.few_shot.steps})
    if name == "gradient":
        gradient.ridge_strengths = []
    return OmegaConf.merge(c, {"few_shot": gradient})


def main(argv: list[str]) -> None:
    wires_arg = argv[0] if argv and "=" not in argv[0] else None
    cfg = compose_config("calibrate", [a for a in argv if "=" in a])
    c = cfg.calibrate
    wires = wires_arg.split(",") if wires_arg else list(c.shared_wires) + list(c.validation_wires) + list(c.blind_wires)
    torch.set_num_threads(1)
    net, card = load_shared(shared_dir(cfg))
    norm = Normalization.from_dict(card["normalization"])
    report = Path(cfg.paths.reports) / "calibrate.json"
    refs = {w: r["reference_rmse_mm"] for w, r in json.loads(report.read_text())["wires"].items()} \
        if report.exists() else {}
    seconds = [float(s) for s in c.curve_seconds]
    print(f"test RMSE / per-wire NN10 ({report if refs else 'no report: RMSE in mm'}); "
          f"seconds of the calibration excitation: {', '.join(f'{s:g}' for s in seconds)}")
    for w in wires:
        card_w = wire_card(cfg, w, run_card_ambient_C(Path(cfg.paths.interim) / w))
        d = processed_dir(cfg, w)
        spec = load_spec(d)
        test = scoring_subset(load_wire_split(d, card_w, "test", str(c.normalization)), int(c.score_stride))
        recording = record_calibration(cfg, w, max(seconds), spec, card_w)
        unit = refs.get(w, 1.0)
        print(f"{w:22s} zero-shot {score(net, None, test, norm) / unit:6.3f}")
        for name in VARIANTS:
            vc = variant_config(c, name)
            row, fit_s = [], 0.0
            for s in seconds:
                start = time.perf_counter()
                calib = calibrate_on(net, norm, recording.first_seconds(s, spec["sample_rate_Hz"]), vc)
                fit_s += time.perf_counter() - start
                row.append(score(net, calib, test, norm) / unit)
            print(f"{'':22s} {name:17s} " + " ".join(f"{r:6.3f}" for r in row)
                  + f"   (fit {fit_s / len(seconds):.2f} s per calibration)", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
