"""Export trained models to ONNX and C, check parity, profile on an emulated Cortex-M7 (DVC stage `export`).

    python pipelines/export.py
    python pipelines/export.py 'export.models=[nn10]' export.mcu.enabled=false
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="export", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.export.stage import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
