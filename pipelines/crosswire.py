"""Cross-wire generalization of NN10 (DVC stage `crosswire`).

    python pipelines/crosswire.py
    python pipelines/crosswire.py crosswire.few_shot_seconds=30
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="crosswire", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.nets.crosswire import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
