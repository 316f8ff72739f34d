"""What the controllers' inverse models read from a displacement trajectory besides the displacement itself.

In the band the controllers track, the current that holds the wire at a displacement D is not a function of D
(scripts/diagnose_inverse_models.py, type 1 at profile full): the best any f(D) does on held-out data is the
linear fit's 7.3 mA, and with seed 001's direction tag f(D, tag) is within 7 % of the linear fit on the same
inputs. What the current depends on besides D is

- the hysteresis branch and the inner loops: where the motion last reversed. The play (backlash) operator of
  radius r (Brokate & Sprekels, *Hysteresis and Phase Transitions*, 1996, sec. 2.3) keeps that memory; a weighted
  sum of plays is the Prandtl-Ishlinskii model, a standard inverse-hysteresis feedforward (Kuhnen, "Modeling,
  identification and compensation of complex hysteretic nonlinearities", Eur. J. Control 9, 2003);
- the direction of the recent motion: the sign of ``D - play_r(D)`` with a small radius, a tag with a dead band.
  The sign of ``np.gradient(D)`` (the former tag) flips 207-235 times a second on the rig's laser data of types
  1-3 (its 0.3 um noise decides it whenever the wire moves slowly); with the dead band, 0.1-0.3 times a second;
- the rate: a wire that transforms faster needs more heating (latent heat, thermal lag), the velocity dD/dt.

Every feature is causal, so a controller computes it at each tick from its target exactly as the models were
fitted on the characterization data (:class:`MotionFeatures` per tick, the array functions over a sequence).
"""

from __future__ import annotations

import numpy as np
from numba import njit

# The direction tag's dead band as a fraction of the wire's stroke: 1 % (31 um on type 1) is 100 x the laser's
# noise (0.3 um RMS) and below any reversal the scenarios command (their levels span >= 10 % of the stroke).
TAG_DEADBAND_FRACTION_OF_STROKE = 0.01
# The velocity's first-order filter: 0.1 s leaves 0.003 mm/s of the laser's noise in the derivative against
# in-band rates of 0.1 mm/s (median) to 1.9 mm/s (99th percentile) on type 1's characterization data.
VELOCITY_TAU_S = 0.1


@njit(cache=True)
def play_operator(x: np.ndarray, radius: float) -> np.ndarray:
    """The play operator of ``radius`` over a sequence, starting centred on ``x[0]``."""
    out = np.empty_like(x)
    p = x[0]
    for k in range(x.shape[0]):
        p = max(x[k] - radius, min(x[k] + radius, p))
        out[k] = p
    return out


@njit(cache=True)
def filtered_velocity(x: np.ndarray, tau_s: float, dt_s: float) -> np.ndarray:
    """dx/dt through a causal first-order filter of time constant ``tau_s`` (0 at the first sample)."""
    alpha = dt_s / (tau_s + dt_s)
    out = np.zeros_like(x)
    v = 0.0
    for k in range(1, x.shape[0]):
        v += alpha * ((x[k] - x[k - 1]) / dt_s - v)
        out[k] = v
    return out


def direction_tag(d_mm: np.ndarray, deadband_mm: float) -> np.ndarray:
    """+1 while the recent motion rises (or from the start), -1 while it falls: the sign of ``D - play(D)``,
    which changes only once the motion has reversed by more than ``2 deadband_mm``."""
    d = np.ascontiguousarray(d_mm, float)
    return np.where(d - play_operator(d, float(deadband_mm)) >= 0.0, 1.0, -1.0)


def motion_features(d_mm: np.ndarray, deadband_mm: float, dt_s: float, tau_s: float = VELOCITY_TAU_S) -> np.ndarray:
    """``(D, direction tag, dD/dt)`` per sample of a displacement sequence [mm, 1, mm/s]."""
    d = np.ascontiguousarray(d_mm, float)
    return np.c_[d, direction_tag(d, deadband_mm), filtered_velocity(d, float(tau_s), float(dt_s))]


class MotionFeatures:
    """:func:`motion_features` one tick at a time (a controller's view of its target); same arithmetic."""

    def __init__(self, deadband_mm: float, dt_s: float, tau_s: float = VELOCITY_TAU_S):
        self.deadband_mm, self.dt_s, self.tau_s = float(deadband_mm), float(dt_s), float(tau_s)
        self.reset()

    def reset(self) -> None:
        self._play = self._prev = None
        self._v = 0.0

    def step(self, d_mm: float) -> tuple[float, float, float]:
        if self._prev is None:
            self._play = d_mm
        else:
            self._v += self.dt_s / (self.tau_s + self.dt_s) * ((d_mm - self._prev) / self.dt_s - self._v)
        self._play = max(d_mm - self.deadband_mm, min(d_mm + self.deadband_mm, self._play))
        self._prev = d_mm
        return d_mm, (1.0 if d_mm - self._play >= 0.0 else -1.0), self._v
