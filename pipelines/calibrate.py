"""Cross-wire calibration of one shared self-sensing model (DVC stage `calibrate`).

    python pipelines/calibrate.py                                  # the stage: shared model, curves, exports
    python pipelines/calibrate.py wire=flexinol_100um seconds=60   # calibrate one wire on 60 s of laser data
    python pipelines/calibrate.py wire=flexinol_25um seconds=0     # zero-shot: run card + cold resistance only
    python pipelines/calibrate.py wire=flexinol_25um seconds=0 R_cold_ohm=178.4   # a new wire, no logs: unscored
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="calibrate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.nets.calibrate import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
