"""Build the reproduced Table 1 from the sweep's model cards (second half of DVC stage `sweep`).

    python pipelines/table1.py table1.wire=type1
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="table1", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.nets.table1 import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
