"""Train one self-sensing network on one wire; `-m` runs a Hydra multirun sweep (joblib, both cores).

    python pipelines/train.py model=nn10 wire=type1
    python pipelines/train.py -m 'model=glob(nn*)' wire=type1
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="train", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.nets.train import train_one

    run_entry(train_one, cfg)


if __name__ == "__main__":
    main()
