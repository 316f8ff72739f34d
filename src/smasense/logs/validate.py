"""Row-level checks of a raw log, chunk by chunk: each unusable row gets exactly one reason (the first that applies).

Reasons, in the order they are checked:

- ``malformed_row``: the line does not split into the header's fields, or the last line has no line end
  (it may be cut off: a row that cannot be shown complete is never kept)
- ``missing_value``: an empty or NaN field (``nan``, ``+nan``, ``-nan``, ``NA``, ``null``, ...)
- ``non_numeric``: a field that is not a number
- ``non_integer``: an ADC count (or tick) with a fraction
- ``tick_out_of_range``: a tick (or ``t_s`` x rate) that is infinite or at or beyond 2^53 (not a counter value:
  2^53 + 1 is read as the float 2^53, so 2^53 itself cannot be told from a larger tick)
- ``adc_out_of_range``: an ADC count outside ``[0, 2^bits - 1]`` (or infinite)
- ``adc_saturated``: a channel at full scale (any channel) or at zero (laser: beam out of range)
- ``out_of_physical_range``: a physical-unit value outside ``ingest.physical_range`` (or infinite)
- ``off_sampling_grid``: a physical-unit time stamp more than ``GRID_TOLERANCE_SAMPLES`` from the grid, after
  the grid is aligned to the log's own clock (a DAQ with its own clock: its offset, and its rate where the
  stamps show one; see ``Validator._fit_clock`` and ``_align_clock``)
- ``tick_jump``: a tick out of line with the rows around it: keeping it would put more than one of the
  ``TICK_LOOKAHEAD_ROWS`` rows that follow out of order (one corrupt counter value, wild or one digit flipped
  upwards, is one bad row, not a jump of the whole log), or it opens a gap that none of the rows after it
  continues (a wild tick before a counter restart)
- ``tick_out_of_order``: a tick below the last kept one, unless the counter started again: within
  ``RESTART_MAX_TICK`` of 0, with more of the rows after it counting on from it than from the last kept tick (one
  at least), and not a block of rows sent again (ticks and values those of rows already kept): a logger restart
  without a header, or a counter wrapped at its width, 2^16 or 2^32: a new segment, with a warning
- ``duplicate_tick``: a tick equal to the last kept one; of rows with one tick in a row, the one that fits the
  ticks on its side is kept (the first where the last kept tick is one below, the last where the next row is one
  above: a tick flipped by one onto its neighbour's costs its own row), the first where they are one line
  repeated, none where both or neither fit

Gaps (missing ticks) lose no rows: they split the run into contiguous segments, and no filter or
window crosses a segment boundary. The tick checks need ``TICK_LOOKAHEAD_ROWS`` rows of look-ahead, which a
chunk carries over to the next one, so that a log gives the same result however it is cut into chunks.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from numba import njit

from smasense.logs.calibration import card_to_physical
from smasense.logs.errors import IngestError
from smasense.logs.reader import Chunk, LogFormat

REASONS = ("malformed_row", "missing_value", "non_numeric", "non_integer", "tick_out_of_range", "adc_out_of_range",
           "adc_saturated", "out_of_physical_range", "off_sampling_grid", "tick_jump", "tick_out_of_order",
           "duplicate_tick")
GRID_TOLERANCE_SAMPLES = 0.25   # a time stamp within a quarter sample of the (aligned) grid is that tick
TICK_LOOKAHEAD_ROWS = 8         # rows after a tick that judge it (bursts of up to 3 wild ticks are caught)
CLOCK_FIT_ROWS = 1000          # a physical-unit log's step and grid offset come from its first good rows
# ... found among the recording's first CLOCK_WAIT_MAX_ROWS rows: a log with fewer good rows there is fitted on
# those it has (its rows are held in memory until the fit: this bounds that memory, about 50 bytes a row)
CLOCK_WAIT_MAX_ROWS = 1 << 18
CLOCK_REFIT_ROWS = 1000        # a drifting clock's offset and rate are refitted on the recent rows, this often
# The refit weighs each row by exp(-age / CLOCK_MEMORY_ROWS) (exponential forgetting): a rate that changes
# (a crystal warming, tens of ppm over minutes) is followed, where one line through all rows so far bends away
# from the stamps. The fitted line at the newest row then lags a rate changing by r per row by about
# r * CLOCK_MEMORY_ROWS^2 samples: 10 s of samples keeps that under 0.001 sample for 10 ppm over 30 min (and
# under the 0.25-sample tolerance up to about 2500 ppm per minute), while averaging 10^4 stamps keeps the rate's
# own noise negligible (stamps at 0.1 us resolution: under 10^-9 sample per row).
CLOCK_MEMORY_ROWS = 10000.0
# A DAQ timebase is a quartz oscillator, accurate to tens of ppm (NI USB-6341: 50 ppm of the sample rate,
# https://knowledge.ni.com/KnowledgeArticleDetails?id=kA00Z0000019NMWSA2). Twenty times that is still a clock
# that keeps the pipeline's time: across the network's 0.9 s input window a 1000 ppm clock puts a sample
# 0.9 ms (under one sample) from its nominal time. A larger rate error is a wrong run card or a DAQ not
# sampling at the pipeline's rate: the file is rejected.
MAX_CLOCK_RATE_ERROR = 1e-3
MAX_TICK = float(2 ** 53)       # from this on a float64 no longer holds every integer: a tick must be below it
# A counter that falls back to within this many ticks of 0 and counts on from there (``_starts_again``) is a
# logger restarted without writing a header, or a counter wrapped (at 2^16, 2^32: whatever its width): a new
# recording, in a new segment (its rows are kept). A logger counts from 0 or 1; the margin allows for a few first
# rows lost. A fall to anywhere else, or rows with the ticks and values of rows already kept (a block of rows sent
# again, ``_resent``), stays out of order: those rows are already kept.
RESTART_MAX_TICK = 16
# the ticks a restart's look-ahead reaches (two a row): the rows of a recording kept at these ticks are remembered
# (33 rows: bounded memory), so that a block sent again near 0 is told from a restart
HISTORY_TICKS = RESTART_MAX_TICK + 2 * TICK_LOOKAHEAD_ROWS
# an ADC log whose counter skips ticks between most rows is rejected (``Validator._check_tick_step``) from this many
# rows kept on: fewer are too few to show a habit (one damaged tick of a short log opens two gaps)
MIN_ROWS_STEP_CHECK = 10
_KEEP, _JUMP, _OUT_OF_ORDER, _DUPLICATE, _RESTART = 0, 1, 2, 3, 4
_TICK_REASON = {_JUMP: "tick_jump", _OUT_OF_ORDER: "tick_out_of_order", _DUPLICATE: "duplicate_tick"}
_OUTPUTS = ("sample", "v_V", "i_mA", "d_mm", "segment", "line")
_JUDGED = ("ticks", "v_V", "i_mA", "d_mm")  # what the tick order is judged on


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
    warnings: list[str] = field(default_factory=list)
    lines: np.ndarray | None = None  # file line of each kept row

    @property
    def rows_kept(self) -> int:
        return len(self.sample)

    def reason_counts(self) -> dict[str, int]:
        return count_reasons(r[1] for r in self.quarantine)


def count_reasons(reasons) -> dict[str, int]:
    counts = dict.fromkeys(REASONS, 0)
    for reason in reasons:
        counts[reason] += 1
    return {k: v for k, v in counts.items() if v}


def _shown(x: float) -> str:
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


@njit(cache=True)
def _resent(ticks, v, i, d, k, end, early):
    """Whether rows ``k:end`` are rows of this recording sent again (a logger re-sending what it already sent):
    most of those whose tick is remembered (``early``: the recording's first ``HISTORY_TICKS`` ticks, where a
    resend could pass for a restart) have that kept row's tick and values, and those values vary. A restarted
    logger measures anew: its rows do not repeat the old ones' varying values; values that stay constant (an
    idle rig) are what a restarted logger measures too: no evidence of a resend."""
    compared = 0
    same = 0
    varied = False
    for j in range(k, end):
        t = ticks[j]
        if 0 <= t <= HISTORY_TICKS and early[t, 0] == 1.0:
            compared += 1
            if early[t, 1] == v[j] and early[t, 2] == i[j] and early[t, 3] == d[j]:
                same += 1
                varied = varied or not (v[j] == v[k] and i[j] == i[k] and d[j] == d[k])
    return varied and 2 * same > compared


@njit(cache=True)
def _starts_again(ticks, k, end, last):
    """Whether the rows after ``ticks[k]`` (up to ``end``) count on from it rather than from ``last``, the last kept
    tick: a counter started again at ``ticks[k]``. A row between the two (above the new start, at or below
    ``last``) can only follow the new counter; a row above ``last`` and beyond two ticks a row from the new start
    follows the old one; a row in reach of both is no evidence. More rows must follow the new counter than the old
    one (so one wild value, or a real gap, after a restart does not undo it), one at least (a restart in the log's
    last two rows is kept; a single low tick at its end is not shown a restart)."""
    x = ticks[k]
    new = 0
    old = 0
    for j in range(k + 1, end):
        t = ticks[j]
        if x < t <= last:
            new += 1
        elif t > last and t > x + 2 * (j - k):
            old += 1
    return new >= 1 and new > old


@njit(cache=True)
def _judge_ticks(ticks, v, i, d, state, early, lookahead, decide, status, segment):
    """Decide each tick against the last kept one and the ``lookahead`` ticks after it (see module doc);
    number the segments of the kept rows (a new one after each gap).

    ``v, i, d``: the rows' values (a resend, and which of two rows with one tick is the real one, are told by
    them). ``state``: int64 [last kept tick, whether there is one, segment, gaps, missing ticks, largest gap,
    restarts without a header, a tick whose rows are all quarantined (two rows of it that cannot be told apart),
    whether there is one], updated in place; ``early``: float64 (HISTORY_TICKS + 1, 4), [kept, v, i, d] of the
    recording's rows by tick, updated in place. Decides the first ``decide`` rows; the rest of ``ticks`` is their
    look-ahead (no decision looks further than ``lookahead`` rows: the same result however the log is cut)."""
    n = len(ticks)
    last, has_last, seg = state[0], state[1] == 1, state[2]
    poison, has_poison = state[7], state[8] == 1
    rising = 0  # ticks[k:rising + 1] strictly increase: no later row in there is below ticks[k]
    for k in range(decide):
        x = ticks[k]
        if rising < k:
            rising = k
        while rising + 1 < n and ticks[rising] < ticks[rising + 1]:
            rising += 1
        if has_last and x == last + 1 and rising >= min(n - 1, k + lookahead) and not has_poison:
            # the common row: the next tick, the look-ahead rising after it: nothing to judge (as below, faster)
            status[k] = _KEEP
            segment[k] = seg
            last = x
            _remember(early, x, v, i, d, k)
            continue
        if has_poison:
            if x == poison:
                status[k] = _DUPLICATE
                continue
            has_poison = False
        end = min(n, k + 1 + lookahead)  # the look-ahead: ticks[k + 1:end]
        if has_last and x < last:
            # a counter at its width's top (2^16 - 1, 2^32 - 1) that goes on at 0 wrapped, whatever the values
            wrapped = x == 0 and (last == 65535 or last == 4294967295)
            if x <= RESTART_MAX_TICK and (wrapped or not _resent(ticks, v, i, d, k, end, early)) and _starts_again(
                    ticks, k, end, last):
                status[k] = _RESTART
                seg += 1
                state[6] += 1
                segment[k] = seg
                last = x
                early[:, 0] = 0.0  # a new recording: the old one's rows are not its own
                _remember(early, x, v, i, d, k)
                continue
            status[k] = _OUT_OF_ORDER
            continue
        if has_last and x == last:
            status[k] = _DUPLICATE
            continue
        # rows right after x with the same tick: which one is the real x is decided below, not by the order
        run_end = k + 1
        if run_end < end and ticks[run_end] == x:
            while run_end < end and ticks[run_end] == x:
                run_end += 1
        gap = has_last and x > last + 1
        if rising < min(n - 1, k + lookahead):
            # keeping x loses every row of the look-ahead that it would put out of order (between the last kept
            # tick and x, or equal to x); dropping x loses x alone: x is a jump where keeping it costs more (so a
            # digit flipped upwards, 21 -> 26, costs its own row only, at the first row too), or, on a tie, where
            # most of the rows seen are below it (the log's last rows: little look-ahead); and a gap that none of
            # the rows after it continues (a wild tick before a counter restart) is not shown a gap (at the log's
            # or a recording's very last row there is nothing to judge it by: it is kept, as its own segment)
            seen = 0
            lost = 0
            below = 0  # of the lost, those below x (a duplicate of x is not evidence against x)
            above = 0
            for j in range(run_end, end):
                seen += 1
                if ticks[j] <= x and (not has_last or ticks[j] > last):
                    lost += 1
                    below += ticks[j] < x
                above += ticks[j] > x
            if lost > 1 or 2 * below > seen or (gap and seen > 0 and above == 0):
                status[k] = _JUMP
                continue
        if run_end > k + 1 and not _same_values(v, i, d, k, run_end):
            # two rows or more with tick x, not one line repeated: the real x is the one whose tick fits its side
            # (this first one: the last kept tick is x - 1; the last one: the row after the run is x + 1); where
            # both fit, or neither where both sides are known, or neither side is known (a recording's only rows:
            # one may be a copy of an earlier recording's row, sent again), none can be shown right: all are
            # quarantined
            left = has_last and x == last + 1
            right_known = run_end < end
            right = right_known and ticks[run_end] == x + 1
            if (left == right and (left or right_known)) or not (has_last or right_known):
                status[k] = _DUPLICATE
                poison, has_poison = x, True
                continue
            if not left:  # a later row of the run is x (or, at the log's end, is judged on its own)
                status[k] = _DUPLICATE
                continue
        status[k] = _KEEP
        if gap:
            seg += 1
            state[3] += 1
            state[4] += x - last - 1
            state[5] = max(state[5], x - last - 1)
        segment[k] = seg
        last = x
        has_last = True
        _remember(early, x, v, i, d, k)
    state[0], state[1], state[2] = last, 1 if has_last else 0, seg
    state[7], state[8] = poison, 1 if has_poison else 0


@njit(cache=True)
def _same_values(v, i, d, k, end):
    for j in range(k + 1, end):
        if not (v[j] == v[k] and i[j] == i[k] and d[j] == d[k]):
            return False
    return True


@njit(cache=True, inline="always")
def _remember(early, x, v, i, d, k):
    if 0 <= x <= HISTORY_TICKS:
        early[x, 0], early[x, 1], early[x, 2], early[x, 3] = 1.0, v[k], i[k], d[k]


_R = {name: k + 1 for k, name in enumerate(REASONS)}  # reason codes of the row kernel (0: none)

# the clock of a physical-unit log, carried across chunks: model stamp x = t_s * rate = a + b * tick
_A, _B, _FIT_RATE, _W, _MEAN_K, _MEAN_X, _C_KK, _C_KX, _K_PREV, _HAS_PREV, _N, _K_LAST, _HAS_LAST = range(13)


@njit(cache=True)
def _align_clock(t_s, rate, reason, clock, off_code, tolerance, refit_rows, memory_rows, ticks):
    """The tick of each good row, ``round((x - a) / b)`` with ``x = t_s * rate``; a row more than ``tolerance``
    from it is off the grid.

    With ``clock[_FIT_RATE]`` set, the model follows a clock whose rate differs from the nominal one: every
    on-grid row that follows its predecessor by one or two ticks (not a wild stamp) joins a running weighted
    least-squares fit of x on the tick, each earlier row's weight decaying by ``1 - 1/memory_rows`` per row
    (weighted Welford updates: stable over millions of rows, bounded memory), and (a, b) are refitted from it
    every ``refit_rows`` such rows. Rows are taken in file order, so the result does not depend on how the log
    is cut into chunks.

    Returns the row where the stamps may start again without a header (-1 if none): a stamp off the grid that
    falls back near 0 (a tick at most ``RESTART_MAX_TICK``), far below the last one on the grid. That row and the
    rest are left unaligned, for a clock fitted again on them (a DAQ started again puts its first stamp anywhere
    on the grid, as after a repeated header); whether it is a restart is then the tick order's to judge."""
    forget = 1.0 - 1.0 / memory_rows
    a, b = clock[_A], clock[_B]
    for j in range(len(t_s)):
        if reason[j] != 0:
            continue
        xj = t_s[j] * rate
        y = (xj - a) / b
        k = np.round(y)
        if abs(y - k) > tolerance:
            if clock[_HAS_LAST] == 1.0 and y <= RESTART_MAX_TICK + 0.5 and clock[_K_LAST] - y > HISTORY_TICKS:
                clock[_A], clock[_B] = a, b
                return j
            reason[j] = off_code
            continue
        ticks[j] = np.int64(k)
        clock[_K_LAST], clock[_HAS_LAST] = k, 1.0
        if clock[_FIT_RATE] == 0.0:
            continue
        if clock[_HAS_PREV] == 1.0 and 0.0 < k - clock[_K_PREV] <= 2.0:
            w = clock[_W] * forget + 1.0  # the older rows' weights decay, the new row weighs 1
            dk = k - clock[_MEAN_K]
            clock[_MEAN_K] += dk / w
            clock[_MEAN_X] += (xj - clock[_MEAN_X]) / w
            clock[_C_KK] = clock[_C_KK] * forget + dk * (k - clock[_MEAN_K])
            clock[_C_KX] = clock[_C_KX] * forget + dk * (xj - clock[_MEAN_X])
            clock[_W] = w
            clock[_N] += 1.0
            if clock[_N] % refit_rows == 0 and clock[_C_KK] > 0:
                b = clock[_C_KX] / clock[_C_KK]
                a = clock[_MEAN_X] - b * clock[_MEAN_K]
        clock[_K_PREV] = k
        clock[_HAS_PREV] = 1.0
    clock[_A], clock[_B] = a, b
    return -1


@njit(cache=True)
def _row_reasons(values, state, adc, full_scale, tick_scale, lo, hi, reason, field, ticks):
    """The first row-level reason of each row (codes ``_R``) and its field, in the module doc's order."""
    for k in range(values.shape[0]):
        r = 0
        f = 0
        for c in range(4):
            if state[k, c] == 1 or (state[k, c] == 0 and np.isnan(values[k, c])):
                r, f = 2, c
                break
        if r == 0:
            for c in range(4):
                if state[k, c] == 2:
                    r, f = 3, c
                    break
        if r == 0 and adc:
            for c in range(4):
                x = values[k, c]
                if np.isfinite(x) and x != np.round(x):
                    r, f = 4, c
                    break
        if r == 0 and not abs(values[k, 0] * tick_scale) < MAX_TICK:
            r, f = 5, 0
        if r == 0 and adc:
            for c in range(1, 4):
                if values[k, c] < 0 or values[k, c] > full_scale:
                    r, f = 6, c
                    break
            if r == 0:
                for c in range(1, 4):
                    if values[k, c] == full_scale:
                        r, f = 7, c
                        break
            if r == 0 and values[k, 3] == 0:
                r, f = 7, 3
        elif r == 0:
            for c in range(1, 4):
                if not (lo[c] <= values[k, c] <= hi[c]):
                    r, f = 8, c
                    break
        reason[k] = r
        field[k] = f
        if r == 0 and adc:
            ticks[k] = np.int64(values[k, 0])


class Validator:
    """Checks a log chunk by chunk; ``feed`` and ``finish`` return the rows decided so far.

    Kept rows come out in file order (physical units, with their segment); quarantine records come out
    sorted by line, each once every earlier line is decided."""

    def __init__(self, fmt: LogFormat, card: dict, sample_rate_Hz: float, physical_range: dict):
        self.fmt, self.card, self.rate = fmt, card, float(sample_rate_Hz)
        self.physical_range = physical_range
        self.full_scale = float((1 << int(card["adc"]["bits"])) - 1)
        self.rows_in = 0
        self.warnings: list[str] = []
        self.phase: float | None = None if fmt.variant == "physical" else 0.0
        self.clock = np.zeros(13)  # see _align_clock: set by _fit_clock
        self.queue: list[dict] = []  # good rows of chunks waiting for the look-ahead of their last ticks
        self.tick_state = np.zeros(9, dtype=np.int64)  # see _judge_ticks
        self.early = np.zeros((HISTORY_TICKS + 1, 4))  # see _judge_ticks
        self.pending: list[tuple[int, str, str, str]] = []
        self.restart_lines: list[int] = []  # the first few rows where the counter started again without a header
        self.headerless_restarts = 0  # ... and how many
        self.waiting: list = []  # physical-unit chunks held until the clock is fitted
        self.waiting_good = 0
        self.waiting_rows = 0
        self.refit_after_fall = False  # see _one_recording
        self.rows_kept = 0
        self.previous_early: np.ndarray | None = None  # the recording before the last repeated header: see _repeats
        self.recording_line = 0  # the first row's line of the recording after the last repeated header

    # ------------------------------------------------------------------ row-level checks
    def _reasons(self, chunk: Chunk) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The first row-level reason (code, field) of each row before the grid check, and ADC ticks."""
        n = len(chunk.values)
        reason, fld, ticks = np.zeros(n, np.int8), np.zeros(n, np.int8), np.zeros(n, np.int64)
        lo, hi = np.full(4, -np.inf), np.full(4, np.inf)
        if self.fmt.variant == "physical":
            for c, name in ((1, "v_V"), (2, "i_mA"), (3, "laser_mm")):
                lo[c], hi[c] = self.physical_range[name]
        adc = self.fmt.variant == "adc"
        _row_reasons(chunk.values, chunk.state, adc, self.full_scale, 1.0 if adc else self.rate, lo, hi, reason, fld,
                     ticks)
        return reason, fld, ticks

    def _row_checks(self, chunk: Chunk, reason: np.ndarray, fld: np.ndarray,
                    ticks: np.ndarray) -> tuple[list, np.ndarray, np.ndarray]:
        """Records of the rows that fail a row-level check; the good rows and their ticks."""
        v = chunk.values
        records = [(line, "malformed_row", "", why) for line, why in chunk.malformed]
        bad = np.flatnonzero(reason)
        for k, r, c in zip(bad.tolist(), reason[bad].tolist(), fld[bad].tolist()):
            shown = chunk.text.get((k, c))
            records.append((int(chunk.lines[k]), REASONS[r - 1], self.fmt.columns[c],
                            shown if shown is not None else _shown(v[k, c])))
        return records, reason == 0, ticks

    def _fit_clock(self, grid: np.ndarray, t_s: np.ndarray, lines: np.ndarray) -> None:
        """The first good time stamps: check the step against the run card; find the grid's offset, and the
        clock's rate where the stamps show one."""
        self.phase = 0.0
        self.clock[_B] = 1.0
        if len(grid) == 0:
            return
        steps = np.diff(np.sort(t_s)) * self.rate  # sorted: swapped or wild rows must not fake the step
        steps = steps[(steps > 0.5) & np.isfinite(steps)]
        if len(steps) >= 2:
            # the commonest step in whole samples (the smaller on a tie), so that the gaps of a short log do not
            # fake it (stamps 0, 1, 4 ms: steps of 1 and 3, a 1 ms clock with a gap); that step must be one
            # sample, and some step must be one sample within 1 % (one damaged stamp of a short log moves the
            # two steps around it, not the others; a clock at another rate moves them all)
            whole = np.round(steps)
            counts = np.bincount(np.minimum(whole, 1e6).astype(np.int64))
            common = int(np.argmax(counts))
            step = float(np.median(steps[whole == common])) / self.rate
            if common != 1 or not np.any(np.abs(steps[whole == 1] - 1.0) <= 0.01):
                raise IngestError(self.fmt.path, f"t_s: time stamps are {step:.6g} s apart but the run card says "
                                  f"sample_rate_Hz = {self.rate:g} (a {1 / self.rate:.6g} s step; lines "
                                  f"{lines[0]}-{lines[-1]})", line=int(lines[0]), field="t_s")
        # the offset of each stamp from its nearest tick, averaged on the circle (an offset of 0.5 wraps)
        frac = grid - np.round(grid)
        angle = np.angle(np.mean(np.exp(2j * np.pi * frac)))
        phase = angle / (2 * np.pi)
        resid = (frac - phase + 0.5) % 1.0 - 0.5
        close = np.abs(resid) <= GRID_TOLERANCE_SAMPLES
        if close.any():
            phase += float(np.median(resid[close]))
        self.phase = phase if abs(phase) > 1e-6 else 0.0
        self.clock[_A] = self.phase
        self._fit_rate(grid, lines)
        if self.phase:
            self._warn(
                f"time stamps are {self.phase / self.rate * 1e3:+.4g} ms off the {self.rate:g} Hz grid (a DAQ "
                f"with its own clock): aligned to the grid (tick = round(t_s x {self.rate:g} "
                f"{'-' if self.phase > 0 else '+'} {abs(self.phase):.4g})); tolerance "
                f"{GRID_TOLERANCE_SAMPLES:g} sample")

    def _fit_rate(self, grid: np.ndarray, lines: np.ndarray) -> None:
        """A least-squares line of the first stamps on their ticks; the rate it finds is followed (``_align_clock``)
        if it brings the stamps closer to their ticks than the offset alone. Stamps that resolve no drift (a
        stamp rounded to the grid, e.g. in whole ms) are best left to the offset: each is its own tick.

        The ticks of these rows are counted from row to row (each step rounded to whole samples: a gap counts
        its missing ticks), never rounded from the stamps themselves, which would hide any rate. A log with
        fewer than CLOCK_FIT_ROWS good rows keeps its offset alone: over under a second a DAQ clock drifts a
        fraction of a sample (0.1 at 100 ppm), and a line through a few stamps is at the mercy of one damaged
        one (over 1000 rows a stamp 0.4 sample off moves the rate by about 2 ppm)."""
        if len(grid) < CLOCK_FIT_ROWS:
            return
        ticks = np.round(grid[0] - self.phase) + np.concatenate([[0.0], np.cumsum(np.round(np.diff(grid)))])
        use = np.abs(ticks - np.median(ticks)) <= 2 * len(grid)  # no wild ticks (a corrupt stamp)
        k, x = ticks[use], grid[use]
        dk = k - k.mean()
        if not (dk @ dk) > 0:
            return
        b = float(dk @ (x - x.mean()) / (dk @ dk))
        a = float(x.mean() - b * k.mean())
        # compared by their mean square: a median would prefer the offset whenever most stamps, rounded to the
        # stamps' resolution, still fall on one value
        resid_rate = (x - a - b * k) / b
        resid_offset = x - self.phase - np.round(x - self.phase)
        if not np.mean(resid_rate ** 2) < np.mean(resid_offset ** 2):
            return
        if abs(b - 1.0) > MAX_CLOCK_RATE_ERROR:
            raise IngestError(self.fmt.path, f"t_s: the time stamps' clock runs {(b - 1.0) * 1e6:+.0f} ppm off the "
                              f"run card's sample_rate_Hz = {self.rate:g} (fitted on the first {len(grid)} rows, "
                              f"lines {lines[0]}-{lines[-1]}): beyond "
                              f"the {MAX_CLOCK_RATE_ERROR * 1e6:.0f} ppm a DAQ clock may be off; correct the run card "
                              "or resample the log to the pipeline's rate", line=int(lines[0]), field="t_s")
        # number the ticks so that the log's first stamp is on its nearest tick (its offset within half a sample):
        # the fit's own offset there, not the circular mean's, which a rate spreads over the fitted rows (600 ppm
        # over 1000 rows moves an offset of 0.4 sample to 1.0, and their mean wraps to -0.3: every tick one high)
        shift = np.round(a + (b - 1.0) * k[0])
        a -= b * shift
        self.clock[_A], self.clock[_B], self.clock[_FIT_RATE] = a, b, 1.0

    def clock_fit(self) -> dict | None:
        """A physical-unit log's clock as aligned (its last recording's, after logger restarts): offset (ms) and
        rate error (ppm, 0 unless followed)."""
        if self.fmt.variant != "physical" or self.phase is None:
            return None
        return {"offset_ms": float(self.clock[_A] / self.rate * 1e3),
                "rate_error_ppm": float((self.clock[_B] - 1.0) * 1e6), "rate_followed": bool(self.clock[_FIT_RATE])}

    def _warn(self, warning: str) -> None:
        if warning not in self.warnings:  # the same for several recordings (logger restarts): said once
            self.warnings.append(warning)

    def _clock_warning(self) -> None:
        """The warning of a followed clock rate, with the rate of the last fit (the recent rows); none where no rate
        is followed, or one shown as +0.0 ppm."""
        a, b = self.clock[_A], self.clock[_B]
        if not self.clock[_FIT_RATE] or abs(b - 1.0) < 0.05e-6:
            return
        self._warn(
            f"time stamps drift from the {self.rate:g} Hz grid: their step is {(b - 1.0) * 1e6:+.1f} ppm off the "
            f"run card's (a DAQ with its own clock): aligned with a fitted offset and rate (least squares of t_s "
            f"on the tick, refitted every {CLOCK_REFIT_ROWS} rows on the recent ones (weights exp(-age / "
            f"{CLOCK_MEMORY_ROWS:g} rows)); tick = round((t_s x {self.rate:g} - a) / b), "
            f"a = {a:.6g}, b = {b:.9f}); tolerance {GRID_TOLERANCE_SAMPLES:g} sample")

    def _to_physical(self, v: np.ndarray, rows) -> list[np.ndarray]:
        """The good rows' V, mA and mm. ADC counts are converted in place where every row is good (the chunk's
        counts are then gone: every record of the chunk is made before this)."""
        columns = [v[rows, c] for c in (1, 2, 3)]  # views of the chunk where rows is slice(None), else copies
        if self.fmt.variant == "adc":
            return [card_to_physical(self.card, ch, x, out=x) for x, ch in zip(columns, ("v", "i", "laser"))]
        return columns

    # ------------------------------------------------------------------ tick order, carried across chunks
    def _judge(self, final: bool) -> tuple[dict, list]:
        """Decide the tick order of every queued chunk that has its look-ahead (all of them if ``final``)."""
        parts, records = [], []
        tick_field = self.fmt.columns[0]
        while self.queue:
            head, look, count = self.queue[0], [], 0
            for later in self.queue[1:]:
                look.append((later, min(len(later["ticks"]), TICK_LOOKAHEAD_ROWS - count)))
                count += look[-1][1]
                if count >= TICK_LOOKAHEAD_ROWS:
                    break
            if count < TICK_LOOKAHEAD_ROWS and not final:
                break
            n = len(head["ticks"])
            status, segment = np.zeros(n, dtype=np.int8), np.zeros(n, dtype=np.int32)
            # the rows whose look-ahead lies in the head are judged on its own ticks, the last ones on their
            # tail and the next chunks' first ticks (no copy of the chunk's rows)
            inner = max(n - TICK_LOOKAHEAD_ROWS, 0)
            judged = [head[k] for k in _JUDGED]
            _judge_ticks(*judged, self.tick_state, self.early, TICK_LOOKAHEAD_ROWS, inner, status, segment)
            tail = [np.concatenate([head[k][inner:], *(later[k][:m] for later, m in look)]) for k in _JUDGED]
            _judge_ticks(*tail, self.tick_state, self.early, TICK_LOOKAHEAD_ROWS, n - inner, status[inner:],
                         segment[inner:])
            restarted = np.flatnonzero(status == _RESTART)
            for k in restarted.tolist():
                self.headerless_restarts += 1
                if len(self.restart_lines) < 5:  # bounded memory: a counter wrapping every 2^16 rows of a long log
                    self.restart_lines.append(int(head["lines"][k]))
            status[restarted] = _KEEP
            bad = np.flatnonzero(status != _KEEP)
            for k in bad.tolist():
                records.append((int(head["lines"][k]), _TICK_REASON[int(status[k])], tick_field,
                                _shown(head["raw"][k])))
            keep = slice(None) if len(bad) == 0 else np.flatnonzero(status == _KEEP)
            self.rows_kept += n - len(bad)
            parts.append({"sample": head["ticks"][keep], "v_V": head["v_V"][keep], "i_mA": head["i_mA"][keep],
                          "d_mm": head["d_mm"][keep], "segment": segment[keep], "line": head["lines"][keep]})
            self.queue.pop(0)
        return concat_kept(parts), records

    @property
    def gaps(self) -> dict:
        return {"count": int(self.tick_state[3]), "missing_ticks": int(self.tick_state[4]),
                "largest_ticks": int(self.tick_state[5])}

    # ------------------------------------------------------------------ the stream
    def feed(self, chunk: Chunk) -> tuple[dict, list]:
        self.rows_in += chunk.rows_in
        reason, fld, ticks = self._reasons(chunk)
        if not chunk.restarts:
            return self._feed_recording(chunk, reason, fld, ticks)
        kept, records, lo = [], [], 0
        for p, part in enumerate(chunk.split_at_restarts()):
            if p:
                k, r = self._restart()
                kept.append(k)
                records.extend(r)
            hi = lo + len(part.lines)
            k, r = self._feed_recording(part, reason[lo:hi], fld[lo:hi], ticks[lo:hi])
            kept.append(k)
            records.extend(r)
            lo = hi
        return concat_kept(kept), records

    def _feed_recording(self, chunk: Chunk, reason: np.ndarray, fld: np.ndarray,
                        ticks: np.ndarray) -> tuple[dict, list]:
        """Rows of one recording (no restart among them)."""
        if self.recording_line is None and len(chunk.lines):  # its first row, in whatever chunk it came
            self.recording_line = int(chunk.lines[0])
        if self.phase is not None:
            return self._process_part(chunk, reason, fld, ticks)
        # a physical-unit recording: its clock is fitted on its first CLOCK_FIT_ROWS good rows, whatever the chunks
        self.waiting.append((chunk, reason, fld, ticks))
        self.waiting_good += int(np.count_nonzero(reason == 0))
        self.waiting_rows += len(reason)
        if self.waiting_good < CLOCK_FIT_ROWS and self.waiting_rows < CLOCK_WAIT_MAX_ROWS:
            return concat_kept([]), []
        return self._fit_and_drain()

    def finish(self) -> tuple[dict, list]:
        head, head_records = self._drain_all()
        kept, records = self._judge(final=True)
        self._check_tick_step()
        self._repeats()
        self._clock_warning()
        if self.headerless_restarts:
            shown = ", ".join(str(x) for x in self.restart_lines) + (", ..." if self.headerless_restarts > 5 else "")
            self._warn(f"the counter started again near 0 without a header on {self.headerless_restarts} line(s) "
                       f"(line {shown}): a logger restart or a counter wrapped; a new segment each")
        return concat_kept([head, kept]), head_records + self._flush(records)

    def _check_tick_step(self) -> None:
        """An ADC log whose counter skips ticks between most of its rows, more ticks than it has bad rows (``0, 2, 4,
        ...``: a logger writing every second sample; ``0, 1000, 2000, ...``: a time stamp in microseconds) does not
        count samples at the run card's rate: rejected naming ``sample`` (its rows were kept, one segment each: a run
        without a window). A physical-unit log's step is checked on its stamps (``_fit_clock``)."""
        gaps, missing = int(self.tick_state[3]), int(self.tick_state[4])
        if (self.fmt.variant != "adc" or self.rows_kept < MIN_ROWS_STEP_CHECK or 2 * gaps <= self.rows_kept
                or missing <= self.rows_in - self.rows_kept):
            return
        raise IngestError(self.fmt.path, f"sample: the counter skips ticks between most rows ({gaps} gaps, "
                          f"{missing} missing ticks, among {self.rows_kept} rows kept): it must count samples at the "
                          f"run card's sample_rate_Hz = {self.rate:g}, one a sample (a logger writing every Nth "
                          "sample, or a time stamp in another unit?)", line=self.fmt.header_line, field="sample")

    def _one_recording(self, t_s: np.ndarray, lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The fit's stamps up to the first that falls back near 0 (where the stamps may start again without a
        header: ``_align_clock``), and without the first one after such a fall (one wild stamp must not tilt the
        next fit; a real restart's next rows fit its clock as well)."""
        if self.refit_after_fall:
            t_s, lines = t_s[1:], lines[1:]
            self.refit_after_fall = False
        x = t_s * self.rate
        fall = np.flatnonzero((x <= RESTART_MAX_TICK + 0.5) & (np.maximum.accumulate(x) - x > HISTORY_TICKS))
        # after HISTORY_TICKS rows at least (README): one wild first stamp (0.001 -> 10000 s) made every stamp after
        # it a fall, and the rate was fitted on that one stamp (a drifting clock's later rows all off the grid)
        fall = fall[fall > HISTORY_TICKS]
        return (t_s[:fall[0]], lines[:fall[0]]) if len(fall) else (t_s, lines)

    def _drain_all(self) -> tuple[dict, list]:
        """Every waiting row checked (the recording ends): fitted on its rows, and again on those of each
        recording started again among them."""
        parts, records = [], []
        while self.phase is None:
            kept, flushed = self._fit_and_drain()
            parts.append(kept)
            records.extend(flushed)
        return concat_kept(parts), records

    def _fit_and_drain(self) -> tuple[dict, list]:
        """Fit the clock on the waiting rows of the recording (its first good ones), then check them all."""
        first_run, first_lines = [], []
        need, rows_left = CLOCK_FIT_ROWS, CLOCK_WAIT_MAX_ROWS
        # taken off first: their rows may start a recording again, whose rows then wait for its own fit
        waiting, self.waiting, self.waiting_good, self.waiting_rows = self.waiting, [], 0, 0
        for c, r, _, _ in waiting:
            # only the rows the fit uses are copied; those of the first CLOCK_WAIT_MAX_ROWS rows, however the
            # chunks fell
            good = np.flatnonzero(r[:rows_left] == 0)[:need]
            rows_left -= min(len(r), rows_left)
            first_run.append(c.values[good, 0])
            first_lines.append(c.lines[good])
            need -= len(good)
            if need == 0:
                break
        t_s = np.concatenate([np.zeros(0)] + first_run)
        lines = np.concatenate([np.zeros(0, np.int64)] + first_lines)
        t_s, lines = self._one_recording(t_s, lines)
        self._fit_clock(t_s * self.rate, t_s, lines)
        parts, records = [], []
        for chunk, reason, fld, ticks in waiting:
            if self.phase is None:  # a recording started again in an earlier one of them: these wait for its fit
                kept, flushed = self._feed_recording(chunk, reason, fld, ticks)
            else:
                kept, flushed = self._process_part(chunk, reason, fld, ticks)
            parts.append(kept)
            records.extend(flushed)
        return concat_kept(parts), records

    def _restart(self) -> tuple[dict, list]:
        """A repeated header: the logger restarted. The rows so far are judged without look-ahead past it; the
        new recording's counter is judged afresh (it may start again from 0), in a new segment; a physical-unit
        recording's clock is fitted afresh on its own first rows (a DAQ started again puts its first stamp
        anywhere on the grid: one recording's offset would put every row of the next off the grid)."""
        head, head_records = self._drain_all()
        kept, records = self._judge(final=True)
        if self.tick_state[1]:
            self.tick_state[1] = 0
            self.tick_state[2] += 1
        self.tick_state[8] = 0
        self._repeats()
        self.previous_early, self.recording_line = self.early.copy(), None  # set by its first row
        self.early[:, 0] = 0.0
        if self.fmt.variant == "physical":
            self._forget_clock()
        return concat_kept([head, kept]), head_records + self._flush(records)

    def _repeats(self) -> None:
        """A warning where the recording after a repeated header began with the rows the one before it began with
        (their first HISTORY_TICKS ticks, values varying), or is a short one (fewer than TICK_LOOKAHEAD_ROWS rows,
        too few to show its values vary) whose rows at the ticks both have are those of the one before: the same
        export joined on twice (``cat a.csv a.csv``), or rows of it sent again. Its rows are kept: telling every row of it from a new recording would mean
        remembering every row."""
        if self.previous_early is None:
            return
        before, now = self.previous_early, self.early
        both = (before[:, 0] == 1.0) & (now[:, 0] == 1.0)
        same = np.array_equal(before[both, 1:], now[both, 1:])
        shown = np.count_nonzero(both)
        if same and ((shown >= TICK_LOOKAHEAD_ROWS and np.ptp(now[both, 1:], axis=0).any()) or (
                0 < shown and np.count_nonzero(now[:, 0]) < TICK_LOOKAHEAD_ROWS)):
            self.warnings.append(f"the recording from line {self.recording_line} (after a repeated header) begins "
                                 "with the same rows, ticks and values, as the one before it: the same export joined "
                                 "on twice? Its rows are kept (only a recording's first rows are compared)")

    def _forget_clock(self) -> None:
        """A new recording of a physical-unit log: its clock is fitted afresh on its own first rows."""
        self._clock_warning()
        self.clock[:] = 0.0
        self.phase = None

    def _process_part(self, chunk: Chunk, reason: np.ndarray, fld: np.ndarray,
                      ticks: np.ndarray) -> tuple[dict, list]:
        if self.fmt.variant == "physical":
            # fld is 0 (t_s) for the rows it puts off the grid
            stop = _align_clock(chunk.values[:, 0], self.rate, reason, self.clock, _R["off_sampling_grid"],
                                GRID_TOLERANCE_SAMPLES, CLOCK_REFIT_ROWS, CLOCK_MEMORY_ROWS, ticks)
            if stop >= 0:
                # stamps started again off this clock's grid without a header: the rows from there wait for a
                # clock fitted on them, the tick order (kept as it is) judges whether the counter restarted
                head, rest = replace(chunk, restarts=[stop]).split_at_restarts()
                kept, records = self._process_aligned(head, reason[:stop], fld[:stop], ticks[:stop])
                self._forget_clock()
                self.refit_after_fall = True
                later, later_records = self._feed_recording(rest, reason[stop:], fld[stop:], ticks[stop:])
                return concat_kept([kept, later]), records + later_records
        return self._process_aligned(chunk, reason, fld, ticks)

    def _process_aligned(self, chunk: Chunk, reason: np.ndarray, fld: np.ndarray,
                         ticks: np.ndarray) -> tuple[dict, list]:
        records, good, ticks = self._row_checks(chunk, reason, fld, ticks)
        rows = slice(None) if good.all() else np.flatnonzero(good)
        new = {"lines": chunk.lines[rows], "ticks": ticks[rows], "raw": chunk.values[rows, 0]}
        new.update(zip(("v_V", "i_mA", "d_mm"), self._to_physical(chunk.values, rows)))
        if len(new["ticks"]):
            self.queue.append(new)
        self.pending.extend(records)
        kept, tick_records = self._judge(final=False)
        return kept, self._flush(tick_records)

    def _flush(self, records: list) -> list:
        """The records of every line before the first undecided row, sorted by line."""
        self.pending.extend(records)
        boundary = self.queue[0]["lines"][0] if self.queue else np.iinfo(np.int64).max
        self.pending.sort(key=lambda r: r[0])
        cut = 0
        while cut < len(self.pending) and self.pending[cut][0] < boundary:
            cut += 1
        out, self.pending = self.pending[:cut], self.pending[cut:]
        return out


_EMPTY = {"sample": np.zeros(0, np.int64), "v_V": np.zeros(0), "i_mA": np.zeros(0), "d_mm": np.zeros(0),
          "segment": np.zeros(0, np.int32), "line": np.zeros(0, np.int64)}


def concat_kept(parts: list[dict]) -> dict:
    """The kept rows of several ``feed``/``finish`` calls as one set of arrays."""
    parts = [p for p in parts if len(p["sample"])]
    if len(parts) == 1:
        return parts[0]
    return {k: np.concatenate([p[k] for p in parts]) if parts else _EMPTY[k] for k in _OUTPUTS}
