"""Simulated rig: raw voltage, current and laser logs of every wire (DVC stage `simulate`).

    python pipelines/simulate.py                       # profile=full: 20/5/5 min per wire
    python pipelines/simulate.py profile=smoke         # seconds
    python pipelines/simulate.py simulate.wires=[type1] wires.type1.thermal.convection_W_per_m2K=200

Writes data/raw/<wire>/<wire>_<split>.csv + .run.yaml, reports/simulate.json and
reports/figures/simulate/*.png, and logs the run to MLflow (experiment `simulate`).
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="simulate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.rig.simulate import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
