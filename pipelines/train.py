"""Train one self-sensing network on one wire; `-m` runs a Hydra multirun sweep (joblib, both cores).

    python pipelines/train.py model=nn10 wire=type1
    python pipelines/train.py -m 'model=glob(nn*)' wire=type1
"""

import sys

import hydra
from omegaconf import DictConfig

from smasense.cli import check_group_sweeps, run_entry


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.nets.train import train_one

    run_entry(train_one, cfg)


if __name__ == "__main__":
    check_group_sweeps(sys.argv[1:])  # a sweep that matches no model stops here instead of running nothing
    main()
