"""Fit the kinetic parameters of conf/material/flexinol.yaml to the measured isobaric curves.

    python scripts/calibrate_isobaric.py

Least squares over the 24 transformation temperatures (10/50/90 % strain on heating and cooling at
50/100/150/200 MPa) and the four recoverable strains of data/reference/flexinol_isobaric/. Prints the
fitted values (copy them into the material config) and the residuals; the test
tests/rig/test_calibration.py checks the committed values against the same data.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.optimize import least_squares

from smasense.config import compose_config
from smasense.paths import reference_dir
from smasense.rig.calibration import isobaric_curve, load_measured_isobaric, transformation_points
from smasense.rig.params import rig_from_config, wire_from_config

STRESSES_MPa = (50, 100, 150, 200)
FIELDS = ("equilibrium_temperature_C", "clausius_clapeyron_Pa_per_K", "spinodal_superheat_K",
          "spread_lower_K", "spread_lower_K_per_MPa", "spread_upper_K", "spread_upper_K_per_MPa",
          "transformation_strain")
SCALE = np.array([1.0, 1e6, 1.0, 1.0, 0.01, 1.0, 0.01, 0.001])  # to make the fit well conditioned


def residuals(theta, base, rig, measured):
    wire = dataclasses.replace(base, **dict(zip(FIELDS, theta * SCALE)))
    out = []
    for stress, m in zip(STRESSES_MPa, measured):
        s = transformation_points(isobaric_curve(wire, rig, stress))
        out += list(np.subtract(s["heating_C"], m["heating_C"])) + list(np.subtract(s["cooling_C"], m["cooling_C"]))
        out.append((s["recoverable_strain"] - m["recoverable_strain"]) / 0.001)  # 0.1 % strain ~ 1 K
    return np.nan_to_num(np.array(out), nan=50.0)


def main() -> None:
    cfg = compose_config("simulate")
    base = wire_from_config(cfg.wires.type1)
    rig = rig_from_config(cfg.rig)
    measured = [transformation_points(load_measured_isobaric(
        reference_dir() / "flexinol_isobaric" / f"filtered_data_{s}MPa.txt")) for s in STRESSES_MPa]
    theta0 = np.array([getattr(base, f) for f in FIELDS]) / SCALE
    theta0[-1] = 41.2
    fit = least_squares(residuals, theta0, args=(base, rig, measured), diff_step=1e-3)
    print("fitted (SI units inside WireParams):")
    for f, v in zip(FIELDS, fit.x * SCALE):
        print(f"  {f}: {v:.6g}")
    r = residuals(fit.x, base, rig, measured)
    print("residuals per stress [heating 90/50/10 %, cooling 10/50/90 % (K), recoverable strain (0.1 %)]:")
    for k, s in enumerate(STRESSES_MPa):
        print(f"  {s:3d} MPa:", np.round(r[7 * k:7 * k + 7], 2))
    print(f"max |temperature residual| = {np.max(np.abs(np.delete(r, np.arange(6, 28, 7)))):.2f} K")


if __name__ == "__main__":
    main()
