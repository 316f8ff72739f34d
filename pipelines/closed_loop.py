"""Closed-loop evaluation: sensor-based vs self-sensing-based control (DVC stage `closedloop`).

    python pipelines/closed_loop.py
    python pipelines/closed_loop.py 'closedloop.controllers=[pi_feedforward]' 'closedloop.wires=[type1]'
"""

import hydra
from omegaconf import DictConfig

from smasense.cli import run_entry


@hydra.main(config_path="../conf", config_name="closedloop", version_base="1.3")
def main(cfg: DictConfig) -> None:
    from smasense.control.stage import run_stage

    run_entry(run_stage, cfg)


if __name__ == "__main__":
    main()
