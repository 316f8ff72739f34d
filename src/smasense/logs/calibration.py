"""ADC counts to physical units with a run card's per-channel linear calibration."""

from __future__ import annotations

import numpy as np


def counts_to_pin_V(counts: np.ndarray, bits: int, reference_V: float, out: np.ndarray | None = None) -> np.ndarray:
    """Volts at the ADC pin for integer counts of a ``bits``-bit converter over ``[0, reference_V]``
    (into ``out``, float64, if given: it may be ``counts`` itself)."""
    return np.multiply(counts, reference_V / ((1 << bits) - 1), dtype=np.float64, out=out)


def counts_to_physical(counts: np.ndarray, gain_per_V: float, offset: float, bits: int,
                       reference_V: float, out: np.ndarray | None = None) -> np.ndarray:
    """``gain * pin_V + offset``: V, mA or mm depending on the channel's calibration (into ``out`` if given)."""
    physical = counts_to_pin_V(counts, bits, reference_V, out)
    physical *= gain_per_V  # in place: ingest converts millions of rows
    physical += offset
    return physical


def card_to_physical(card: dict, channel: str, counts: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Convert one channel (``"v"``, ``"i"`` or ``"laser"``) with the run card's calibration (into ``out`` if
    given: ingest converts a chunk's float64 counts in place, no new memory per chunk)."""
    cal = card["calibration"][channel]
    return counts_to_physical(counts, cal["gain_per_V"], cal["offset"], card["adc"]["bits"],
                              card["adc"]["reference_V"], out)
