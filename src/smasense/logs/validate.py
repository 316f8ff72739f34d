"""Row-level checks of a raw log: each unusable row gets exactly one reason (the first that applies).

Reasons, in the order they are checked:

- ``malformed_row``: the line does not split into the header's number of fields (e.g. truncated last line)
- ``missing_value``: an empty or NaN field
- ``non_numeric``: a field that is not a number
- ``non_integer``: an ADC count with a fraction
- ``adc_out_of_range``: an ADC count outside ``[0, 2^bits - 1]``
- ``adc_saturated``: a channel at full scale (any channel) or at zero (laser: beam out of range)
- ``out_of_physical_range``: a physical-unit value outside ``ingest.physical_range``
- ``off_sampling_grid``: a physical-unit time stamp more than a quarter sample from the grid
- ``tick_out_of_order``: a tick below an earlier one
- ``duplicate_tick``: a tick equal to an earlier one (the first is kept)

Gaps (missing ticks) lose no rows: they split the run into contiguous segments, and no filter or
window crosses a segment boundary.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smasense.logs.calibration import card_to_physical
from smasense.logs.errors import IngestError
from smasense.logs.reader import RawTable

REASONS = ("malformed_row", "missing_value", "non_numeric", "non_integer", "adc_out_of_range", "adc_saturated",
           "out_of_physical_range", "off_sampling_grid", "tick_out_of_order", "duplicate_tick")


@dataclass
class Validated:
    """The usable rows in physical units, and every quarantined row with its reason."""

    sample: np.ndarray       # int64 tick
    v_V: np.ndarray
    i_mA: np.ndarray
    d_mm: np.ndarray
    segment: np.ndarray      # int32, increments at each gap
    quarantine: list[tuple[int, str, str, str]]  # (line, reason, field, value)
    rows_in: int
    gaps: dict

    @property
    def rows_kept(self) -> int:
        return len(self.sample)

    def reason_counts(self) -> dict[str, int]:
        counts = dict.fromkeys(REASONS, 0)
        for _, reason, _, _ in self.quarantine:
            counts[reason] += 1
        return {k: v for k, v in counts.items() if v}


class _Quarantine:
    """Assigns each row at most one reason, in check order."""

    def __init__(self, table: RawTable):
        self.table = table
        self.bad = np.zeros(len(table.lines), dtype=bool)
        self.records: list[tuple[int, str, str, str]] = [(line, "malformed_row", "", text)
                                                         for line, text in table.malformed]

    def flag(self, mask: np.ndarray, reason: str, field: str) -> None:
        new = mask & ~self.bad
        if not new.any():
            return
        idx = np.flatnonzero(new)
        if self.table.text is not None:
            shown = self.table.text[field][idx] if field in self.table.text else np.full(len(idx), "")
        else:
            shown = self.table.values[field][idx] if field in self.table.values else np.full(len(idx), np.nan)
        self.records.extend(zip(self.table.lines[idx].tolist(), [reason] * len(idx), [field] * len(idx),
                                [str(v) for v in shown]))
        self.bad |= new


def validate(table: RawTable, card: dict, sample_rate_Hz: float, physical_range: dict) -> Validated:
    """Check every row of ``table``; convert the good ones to physical units (V, mA, mm)."""
    q = _Quarantine(table)
    cols = table.columns
    for c in cols:
        q.flag(table.missing[c], "missing_value", c)
    for c in cols:
        q.flag(table.non_numeric[c], "non_numeric", c)
    v = table.values
    if table.variant == "adc":
        full_scale = (1 << int(card["adc"]["bits"])) - 1
        for c in cols:
            with np.errstate(invalid="ignore"):
                q.flag(np.isfinite(v[c]) & (v[c] != np.round(v[c])), "non_integer", c)
        for c in cols[1:]:
            q.flag((v[c] < 0) | (v[c] > full_scale), "adc_out_of_range", c)
        for c in cols[1:]:
            q.flag(v[c] == full_scale, "adc_saturated", c)
        q.flag(v["laser_adc"] == 0, "adc_saturated", "laser_adc")
        tick_field = "sample"
        ticks = np.where(q.bad, 0, np.nan_to_num(v["sample"])).astype(np.int64)
    else:
        for c in cols[1:]:
            lo, hi = physical_range[c]
            q.flag((v[c] < lo) | (v[c] > hi), "out_of_physical_range", c)
        tick_field = "t_s"
        grid = v["t_s"] * sample_rate_Hz
        nearest = np.round(np.nan_to_num(grid))
        good = ~q.bad
        if good.sum() >= 3:
            step = np.median(np.diff(v["t_s"][good]))
            if not np.isfinite(step) or abs(step * sample_rate_Hz - 1.0) > 0.01:
                raise IngestError(table.path, f"time stamps are {step:.6g} s apart but the run card says "
                                  f"sample_rate_Hz = {sample_rate_Hz:g} (a {1 / sample_rate_Hz:.6g} s step)",
                                  field="t_s")
        q.flag(np.abs(grid - nearest) > 0.25, "off_sampling_grid", "t_s")
        ticks = np.where(q.bad, 0, nearest).astype(np.int64)
    # tick order on the rows still good: compare with the largest earlier good tick
    good = np.flatnonzero(~q.bad)
    if len(good):
        t = ticks[good]
        previous_max = np.concatenate([[np.iinfo(np.int64).min], np.maximum.accumulate(t)[:-1]])
        out_of_order = np.zeros(len(ticks), dtype=bool)
        duplicate = np.zeros(len(ticks), dtype=bool)
        out_of_order[good] = t < previous_max
        duplicate[good] = t == previous_max
        q.flag(out_of_order, "tick_out_of_order", tick_field)
        q.flag(duplicate, "duplicate_tick", tick_field)
    keep = ~q.bad
    sample = ticks[keep]
    if table.variant == "adc":
        v_V = card_to_physical(card, "v", v["v_adc"][keep])
        i_mA = card_to_physical(card, "i", v["i_adc"][keep])
        d_mm = card_to_physical(card, "laser", v["laser_adc"][keep])
    else:
        v_V, i_mA, d_mm = v["v_V"][keep], v["i_mA"][keep], v["laser_mm"][keep]
    steps = np.diff(sample)
    segment = np.concatenate([[0], np.cumsum(steps > 1)]).astype(np.int32) if len(sample) else np.zeros(0, np.int32)
    gap_sizes = steps[steps > 1] - 1
    gaps = {"count": int(len(gap_sizes)), "missing_ticks": int(gap_sizes.sum()),
            "largest_ticks": int(gap_sizes.max()) if len(gap_sizes) else 0}
    q.records.sort(key=lambda r: r[0])
    return Validated(sample, v_V, i_mA, d_mm, segment, q.records, table.rows_in, gaps)
