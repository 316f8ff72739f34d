"""Calibrate a wire's convection coefficient to the seed's static characteristic, eq. (8).

    python scripts/calibrate_static.py            # type 1

Scans `thermal.convection_W_per_m2K` and prints, for each value, the largest deviation of the simulated
average current-displacement curve (slow current cycles, mean of heating and cooling branches) from
eq. (8) over 0.5-2.8 mm, and the stroke. tests/rig/test_calibration.py checks the committed value.
"""

from __future__ import annotations

import dataclasses
import sys

import numpy as np

from smasense.config import compose_config
from smasense.rig.calibration import seed_feedforward_mA, static_characteristic
from smasense.rig.params import rig_from_config, wire_from_config

D_GRID_mm = np.linspace(0.5, 2.8, 24)


def main(wire_name: str = "type1") -> None:
    cfg = compose_config("simulate")
    base = wire_from_config(cfg.wires[wire_name])
    rig = rig_from_config(cfg.rig)
    print(" h [W/m^2K]  max|avg - eq8| [mA]  mean(avg - eq8) [mA]  stroke [mm]")
    for h in np.arange(150.0, 260.0, 10.0):
        wire = dataclasses.replace(base, convection_W_per_m2K=float(h))
        char, _, d = static_characteristic(wire, rig, D_GRID_mm)
        err = char.average_mA - seed_feedforward_mA(D_GRID_mm)
        print(f" {h:9.0f}  {np.max(np.abs(err)):19.2f}  {np.mean(err):20.2f}  {d.max():10.3f}")


if __name__ == "__main__":
    main(*sys.argv[1:])
