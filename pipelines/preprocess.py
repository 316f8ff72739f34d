"""Filter, compute R and P, window and split (DVC stage `preprocess`).

    python pipelines/preprocess.py
    python pipelines/preprocess.py features.filter.sigma_samples=30 features.low_current.policy=mask
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="preprocess", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.features.preprocess import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
