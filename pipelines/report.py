"""Write reports/REPORT.md from every stage's report (DVC stage `report`).

    python pipelines/report.py
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="report", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.report import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
