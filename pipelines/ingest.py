"""Ingest raw rig logs (DVC stage `ingest`).

    python pipelines/ingest.py                          # every data/raw/<wire>/ folder
    python pipelines/ingest.py 'ingest.wires=[type1]' ingest.on_file_error=skip
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="ingest", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.logs.ingest import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
