"""Contiguous segments (one run, split further at gaps): no filter, hold or window crosses a boundary."""

from __future__ import annotations

import numpy as np


def segment_slices(segment: np.ndarray | None, n: int) -> list[slice]:
    """The slices of consecutive equal ``segment`` ids (one slice over all ``n`` samples if None)."""
    if segment is None or n == 0:
        return [slice(0, n)]
    cuts = (np.flatnonzero(np.diff(segment)) + 1).tolist()
    return [slice(a, b) for a, b in zip([0, *cuts], [*cuts, n])]
