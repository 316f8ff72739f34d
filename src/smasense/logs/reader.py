"""Read one raw log (CSV or Parquet, ADC or physical variant) as a stream of chunks of numeric rows.

Nothing is dropped here and nothing is guessed: every data line becomes a row with its file line number
(fields marked missing or non-numeric where they are), or a malformed row with a description; lines that
hold no data (blank, comment, a repeated header) are counted as repairs, not rows.

A CSV is read in blocks of whole lines (bounded memory whatever the file's size). Each block goes through a
compiled scanner that accepts only lines in the strict common form (numbers, delimiters, optional spaces
and quotes) and parses them exactly as Python's ``float`` would; every other line is parsed by the
reference path (``_parse_line``), which decides what it is. Both paths give the same values for the lines
the scanner accepts, so speed never changes a result (``tests/logs/test_fuzz_ingest.py`` checks that).

The habits of real loggers and spreadsheet exports, and what happens to each (README "Raw-log format"):
repaired with a warning: a UTF-8 byte-order mark (also inside the file: exports joined), CRLF line ends, ``;`` or tab delimiters, a decimal comma
(``;``/tab files), spaces or tabs around fields and a trailing delimiter (each where the recording shows it as
a habit: ``_ChunkBuilder._judge_habits``), quoted fields, blank lines, ``#`` comment
lines, a repeated header line (a logger restart: a new segment; one in another column order or delimiter is
read with its own), Excel's ``sep=;`` first line; quarantined row by row: NaN tokens (``nan``, ``+nan``, ``-nan``, ``NA``, ...)
as missing values, infinities (out of range), a last line without a line end (it may be cut off);
rejected as a file: UTF-16/32 text, CR-only line ends, a header without the columns.
"""

from __future__ import annotations

import csv
import math
import os
import re
import sys
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.cpython.unsafe.numbers import leading_zeros
from numba.extending import intrinsic

from smasense.logs.errors import IngestError
from smasense.logs.schema import ADC_COLUMNS, PHYSICAL_COLUMNS

BLOCK_BYTES = 1 << 23            # bytes of whole lines read at a time (memory: a few times this)
MAX_LINE_BYTES = 1 << 20         # a longer "line" is damage (a lost line end), not data
PARQUET_BATCH_ROWS = 1 << 18

# field states of a row
OK, MISSING, NON_NUMERIC = 0, 1, 2
# what the scanner saw on a line it accepted (bit flags), and "leave this line to the reference path"
_SPACE, _CR, _QUOTE, _TRAILING, _SLOW = 1, 2, 4, 8, 128
# a '+' before a number; a tab in or around a field of a ',' or ';' file (the reference path's only: the scanner
# leaves such lines to it); spaces after a number (``_SPACE``: before one), judged apart: ``1302 `` is a last digit
# damaged into a space in a file whose habit is a space before each number (``", "``)
_PLUS, _TAB, _TRAIL_SPACE = 16, 32, 64
_COUNTED_BITS = (0, 1, 2, 3, 6)  # the scanner's repair bits counted per line (``ReadNotes.flag_lines``)
# a per-line repair is applied where the file shows it as a habit, judged on its first rows (``_odd_repairs``)
HABIT_ROWS = 1000
# a repair (or a field's spacing) is a habit where at least HABIT_MIN_LINES of the header and first rows show it and
# they are at least HABIT_SHARE of them: one damaged row of a short recording is no habit
HABIT_MIN_LINES = 2
HABIT_SHARE = 0.25
_ANY_SPACES = -1        # a field's spacing the scanner does not check (fixed-width padding, an ignored column)
_SPACES_SLOW = 1 << 20  # a spacing the scanner never matches (a tab, or several spacings): the reference path judges
HABIT_SAMPLE_BYTES = 65536
SEPARATOR_SPACES = 1  # at most, in a separator between fields: "," or ", " (``_ChunkBuilder._fixed_width``)
_REPAIR_WORDS = {_SPACE: "spaces before numbers stripped", _CR: "CRLF line ends",
                 _QUOTE: "quotes around fields removed", _TRAILING: "trailing delimiter dropped",
                 _TRAIL_SPACE: "spaces after numbers stripped"}

# what a logger writes for "no value"; compared lower-case, after stripping spaces and quotes
_MISSING_TOKENS = {"", "nan", "+nan", "-nan", "na", "n/a", "#n/a", "null", "none", "nil", "-"}
_INF_TOKENS = {"inf": np.inf, "+inf": np.inf, "infinity": np.inf, "+infinity": np.inf,
               "-inf": -np.inf, "-infinity": -np.inf}
_UTF8_BOM = b"\xef\xbb\xbf"
_BOMS = {_UTF8_BOM: None, b"\xff\xfe\x00\x00": "UTF-32", b"\x00\x00\xfe\xff": "UTF-32",
         b"\xff\xfe": "UTF-16", b"\xfe\xff": "UTF-16"}
_DELIMITERS = (",", ";", "\t")


def _number_pattern(decimal: str) -> re.Pattern:
    d = re.escape(decimal)
    return re.compile(rf"[+-]?(?:[0-9]+(?:{d}[0-9]*)?|{d}[0-9]+)(?:[eE][+-]?[0-9]+)?")


@dataclass
class LogFormat:
    """What the header says about the file: variant, delimiter, decimal mark, where each column is."""

    path: Path
    variant: str                      # "adc" or "physical"
    header: list[str]                 # field names as written (stripped), trailing empty name dropped
    slot: np.ndarray                  # int64 per header field: index in ``columns``, or -1 (ignored)
    delimiter: str = ","
    decimal: str = "."
    data_offset: int = 0              # byte offset of the first data line
    repairs: list[str] = field(default_factory=list)
    extra_columns: list[str] = field(default_factory=list)
    header_line: int = 1              # 2 after Excel's ``sep=;`` line

    @property
    def columns(self) -> tuple[str, ...]:
        return ADC_COLUMNS if self.variant == "adc" else PHYSICAL_COLUMNS

    @property
    def field_of(self) -> list[int]:
        """The header position of each of ``columns``."""
        return [self.header.index(c) for c in self.columns]


@dataclass
class Chunk:
    """Consecutive rows of a log: values (NaN unless OK), field states, and the rows that did not split."""

    lines: np.ndarray                 # int64 file line of each row
    values: np.ndarray                # float64 (rows, 4), in ``LogFormat.columns`` order
    state: np.ndarray                 # uint8 (rows, 4): OK, MISSING or NON_NUMERIC
    text: dict[tuple[int, int], str]  # (row, column) -> the field as written, where it is not a number
    malformed: list[tuple[int, str]] = field(default_factory=list)  # (line, description)
    # row positions where a repeated header (a logger restart) starts a new recording: its counter is judged
    # afresh, in a new segment
    restarts: list[int] = field(default_factory=list)

    @property
    def rows_in(self) -> int:
        return len(self.lines) + len(self.malformed)

    def split_at_restarts(self) -> list[Chunk]:
        """The chunk cut at its restarts (the first part may be empty; every later part follows a restart);
        a malformed line goes with the part whose lines it falls between."""
        if not self.restarts:
            return [self]
        bounds = [0, *self.restarts, len(self.lines)]
        first_lines = [int(self.lines[b]) if b < len(self.lines) else np.iinfo(np.int64).max
                       for b in self.restarts]
        parts = []
        for p, (lo, hi) in enumerate(zip(bounds[:-1], bounds[1:])):
            line_lo = first_lines[p - 1] if p else np.iinfo(np.int64).min
            line_hi = first_lines[p] if p < len(first_lines) else np.iinfo(np.int64).max
            parts.append(Chunk(self.lines[lo:hi], self.values[lo:hi], self.state[lo:hi],
                               {(r - lo, c): t for (r, c), t in self.text.items() if lo <= r < hi},
                               [m for m in self.malformed if line_lo <= m[0] < line_hi]))
        return parts


@dataclass
class ReadNotes:
    """Per-file counts of what the reader repaired, turned into report warnings at the end."""

    flag_lines: dict[int, int] = field(default_factory=dict)   # scanner flag -> lines with it
    slow_lines: int = 0  # lines the compiled scanner left to the reference path (speed only: the same values)
    skipped: dict[str, list[int]] = field(default_factory=dict)  # kind -> line numbers (first few kept)
    skipped_count: dict[str, int] = field(default_factory=dict)

    repaired: dict[str, list[int]] = field(default_factory=dict)  # what -> line numbers (first few kept)
    repaired_count: dict[str, int] = field(default_factory=dict)

    def skip(self, kind: str, line: int) -> None:
        _note(self.skipped, self.skipped_count, kind, line)

    def repair(self, what: str, line: int) -> None:
        _note(self.repaired, self.repaired_count, what, line)

    def warnings(self) -> list[str]:
        out = [f"{_REPAIR_WORDS[f]} on {n} line(s)" for f, n in sorted(self.flag_lines.items()) if n]
        for kind, n in self.skipped_count.items():
            out.append(f"{n} {kind} line(s) skipped (line {_first_lines(self.skipped[kind], n)})")
        for what, n in self.repaired_count.items():
            out.append(f"{what} on {n} line(s) (line {_first_lines(self.repaired[what], n)})")
        return out


def _note(shown: dict[str, list[int]], counts: dict[str, int], kind: str, line: int) -> None:
    counts[kind] = counts.get(kind, 0) + 1
    lines = shown.setdefault(kind, [])
    if len(lines) < 5:
        lines.append(line)


def _first_lines(lines: list[int], n: int) -> str:
    return ", ".join(str(x) for x in lines) + (", ..." if n > len(lines) else "")


# ---------------------------------------------------------------------------------------------- header

def _split_header(text: str, delimiter: str) -> list[str]:
    try:
        names = next(csv.reader([text], delimiter=delimiter, skipinitialspace=True))
    except (csv.Error, StopIteration):
        names = text.split(delimiter)
    return [_unquote(n) for n in names]


def _unquote(field_text: str) -> str:
    """A field without the spaces and one pair of double quotes around it."""
    token = field_text.strip(" \t")
    if len(token) >= 2 and token[0] == token[-1] == '"':
        token = token[1:-1].strip(" \t")
    return token


def _resolve_variant(path: Path, header: list[str], line: int = 1) -> tuple[str, list[str]]:
    names = set(header)
    for variant, cols in (("adc", ADC_COLUMNS), ("physical", PHYSICAL_COLUMNS)):
        if set(cols) <= names:
            return variant, [c for c in header if c not in cols]
    best = max((ADC_COLUMNS, PHYSICAL_COLUMNS), key=lambda cols: len(set(cols) & names))
    missing = [c for c in best if c not in names]
    shown = ",".join(header)[:200] or "nothing"
    raise IngestError(path, f"missing column(s) {', '.join(missing)}: the header must hold "
                      f"{','.join(ADC_COLUMNS)} (ADC counts) or {','.join(PHYSICAL_COLUMNS)} (physical units); "
                      f"found {shown!r}{_header_hint(header)}", line=line, field=missing[0])


_NUMBER_TEXT = re.compile(r"[+-]?(?:[0-9]+(?:[.,][0-9]*)?|[.,][0-9]+)(?:[eE][+-]?[0-9]+)?")


def _header_hint(header: list[str]) -> str:
    """What a rejected header most likely did wrong (README "Raw-log format": the habits rejected)."""
    lower = {h.lower() for h in header}
    if any({c.lower() for c in cols} <= lower for cols in (ADC_COLUMNS, PHYSICAL_COLUMNS)):
        return " (the names are case-sensitive: write them as shown)"
    names = set(ADC_COLUMNS) | set(PHYSICAL_COLUMNS)
    for other in ("|", " ", ":"):  # the names in one field: another delimiter (not units after a name)
        if len(header) == 1 and sum(part in names for part in header[0].split(other)) >= 2:
            return f" (delimiter {other!r} is not read: use ',', ';' or tab)"
    if any(h.split(" ")[0].split("[")[0].split("(")[0] in names and h not in names for h in header):
        return " (units belong in the run card, not in the header's names)"
    if header and all(_NUMBER_TEXT.fullmatch(h) for h in header):  # MATLAB's writematrix, csvwrite, dlmwrite
        return " (no header: the first line must name the columns, see README)"
    if len(header) < len(ADC_COLUMNS):
        return (" (the header must be the first line, after an optional 'sep=' line: a preamble before it, "
                "e.g. '# Logger ...' or 'Rate: 1000 Hz', must go)")
    return ""


def format_from_header(path: Path, header: list[str], repairs: list[str], delimiter: str = ",",
                       decimal: str = ".", data_offset: int = 0, header_line: int = 1) -> LogFormat:
    """Check the column names; map each header field to its column (or to -1: ignored with a warning)."""
    if header and header[-1] == "" and len(header) > 1:
        header = header[:-1]
        repairs.append("trailing delimiter dropped from the header")
    variant, extra = _resolve_variant(path, header, header_line)
    cols = ADC_COLUMNS if variant == "adc" else PHYSICAL_COLUMNS
    for c in cols:
        if header.count(c) > 1:
            raise IngestError(path, f"column {c} appears {header.count(c)} times in the header", line=header_line,
                              field=c)
    slot = np.array([cols.index(h) if h in cols else -1 for h in header], dtype=np.int64)
    return LogFormat(path, variant, header, slot, delimiter, decimal, data_offset, repairs, extra, header_line)


_EXCEL_SEPARATOR = re.compile(rb'"?sep=([,;\t])"?\r?')


def _excel_separator(head: bytes) -> str | None:
    """The delimiter named by a first line ``sep=;`` (Excel writes it, and reads it, to fix the delimiter)."""
    first = head.split(b"\n", 1)[0]
    match = _EXCEL_SEPARATOR.fullmatch(first)
    return match.group(1).decode() if match else None


def _lf_cr_line_ends(after_header: bytes, lines: int = 5) -> bool:
    """Whether the lines after the header's LF begin with a CR (LF CR line ends: ``1,2,3\\n\\r4,5,6``): each of
    the first ``lines`` whole lines does (two at least), so one row damaged so is no file's habit."""
    first = after_header.split(b"\n", lines)[:-1]   # the first whole lines only (the head is up to 1 MiB)
    return len(first) >= 2 and all(r.startswith(b"\r") and r[1:].strip(b"\r") for r in first)


def _read_header(path: Path, f) -> LogFormat:
    head = f.read(MAX_LINE_BYTES)
    if not head:
        raise IngestError(path, "empty file (0 bytes)", line=1)
    repairs: list[str] = []
    for bom, encoding in _BOMS.items():
        if head.startswith(bom):
            if encoding:
                raise IngestError(path, f"the file is {encoding} text (byte-order mark {bom.hex(' ')}): "
                                  "save it as UTF-8 (or ASCII) CSV", line=1)
            head = head[len(bom):]
            repairs.append("UTF-8 byte-order mark removed")
            break
    bom_len = 3 if repairs else 0
    skipped, header_line = 0, 1
    forced = _excel_separator(head)
    if forced:  # Excel's first line naming the delimiter: the header is the next line
        skipped, header_line = head.find(b"\n") + 1, 2
        head = head[skipped:]
        repairs.append(f"Excel's 'sep={forced}' line read as the delimiter ({forced!r})")
    end = head.find(b"\n")
    if end < 0 and len(head) == MAX_LINE_BYTES:
        raise IngestError(path, f"no line end in the first {MAX_LINE_BYTES} bytes: not a CSV log", line=1)
    raw = head if end < 0 else head[:end]
    if raw.endswith(b"\r"):
        raw = raw[:-1]
    if raw.endswith(b"\r"):  # CR CR LF: a CRLF file converted to CRLF again
        raise IngestError(path, "lines end in CR CR LF (a CRLF file converted again?): convert the file to LF or CRLF "
                          "line ends", line=header_line)
    if b"\r" in raw:
        raise IngestError(path, "lines end in CR only (classic Mac): convert the file to LF or CRLF line ends",
                          line=header_line)
    if end >= 0 and _lf_cr_line_ends(head[end + 1:]):
        # every row would start with a CR and be lost as malformed: say so once, for the file
        raise IngestError(path, "lines end in LF CR (\\n\\r, e.g. Arduino's Serial.print(\"\\n\\r\")): convert the "
                          "file to LF or CRLF line ends (Serial.println writes CRLF)", line=header_line)
    if b"\x00" in raw:
        raise IngestError(path, "the header holds NUL bytes: not a text CSV (UTF-16 without a byte-order "
                          "mark?)", line=header_line)
    text = raw.decode("utf-8", errors="replace")
    data_offset = bom_len + skipped + (len(head) if end < 0 else end + 1)
    candidates = []
    for delimiter in (forced,) if forced else _DELIMITERS:
        names = _split_header(text, delimiter)
        tried = list(repairs)
        if any(part != _unquote(part) for part in text.split(delimiter)):
            tried.append("spaces or quotes around the header's names removed")
        try:
            fmt = format_from_header(path, names, tried, delimiter, ".", data_offset, header_line)
        except IngestError as exc:
            candidates.append(exc)
            continue
        after_header = head[end + 1:end + 1 + 65536] if end >= 0 else b""
        read = [k for k, column in enumerate(fmt.slot) if column >= 0]
        if delimiter == "," and (quoted := _quoted_decimal_comma(after_header, read)):
            line, what = quoted
            raise IngestError(path, what, line=header_line + line)
        if delimiter != ",":
            fmt.repairs.append(f"delimiter {delimiter!r} instead of ','")
            fmt.decimal = _decimal_mark(after_header, delimiter)
            if fmt.decimal == ",":
                fmt.repairs.append("decimal comma read as a decimal point")
        return fmt
    raise candidates[0]


# a field of a ',' file that is a number with a decimal comma ("0,000" in quotes: a comma in a field is quoted)
_DECIMAL_COMMA_NUMBER = re.compile(r"[ \t]*[-+]?[0-9]*,[0-9]+[ \t]*")
# one written with a thousands separator ("10,000": en-US spreadsheets): 1 to 3 digits, no leading zero, then groups
# of exactly 3 ("0,000" and "5,0000" are decimal commas)
_THOUSANDS_NUMBER = re.compile(r"[ \t]*[-+]?[1-9][0-9]{0,2}(?:,[0-9]{3})+[ \t]*")
QUOTED_DECIMAL_COMMA_LINES = 20  # the first data lines judged for them


def _quoted_decimal_comma(data: bytes, read: list[int]) -> tuple[int, str] | None:
    """Where the first data lines of a ',' file (``data``) hold, in the columns read (``read``: their field
    positions; an ignored text column's ``"2,3"`` is its own), numbers with a comma in quotes as a habit, on at
    least 2 and half of them (a text column's "1,2" now and then is its own): the first such line (1: the header's
    next) and what to say; else None. Such a file is rejected saying so: read as a decimal point, the comma would
    split the number wherever its quotes were lost, and as it is every row was quarantined as non-numeric. The
    comma is a decimal comma (LibreOffice's CSV export in a German locale: ``"0,000","5,000"``) unless every such
    field is written with thousands separators (``"10,000","20,000"``, an en-US export: ``_THOUSANDS_NUMBER``);
    a file of numbers from 1,000 up with exactly 3 decimals (``"5,000"``) reads as either, and is told as such."""
    found, judged = [], 0
    for k, raw in enumerate(data.split(b"\n", QUOTED_DECIMAL_COMMA_LINES)[:QUOTED_DECIMAL_COMMA_LINES]):
        if raw.strip(b" \t\r"):
            judged += 1
            if b'"' not in raw:  # the commonest line: no quotes, so no comma inside a field
                continue
            try:
                fields = next(csv.reader([raw.decode("utf-8", errors="replace").rstrip("\r")]), [])
            except csv.Error:  # a CR inside the line (rows ended by CR alone): not this habit, judged elsewhere
                continue
            fields = [fields[k] for k in read if k < len(fields) and _DECIMAL_COMMA_NUMBER.fullmatch(fields[k])]
            if fields:
                found.append((k + 1, fields))
    if len(found) < 2 or 2 * len(found) < judged:
        return None
    line, fields = found[0]
    if all(_THOUSANDS_NUMBER.fullmatch(f) for _, shown in found for f in shown):
        return line, (f'numbers with thousands separators in quotes ("{fields[0]}") in a \',\' file (a '
                      "spreadsheet's export with the numbers formatted): export them without thousands separators "
                      "(or, if the comma is a decimal comma, with ';' as the field separator)")
    return line, (f'numbers with a decimal comma in quotes ("{fields[0]}") in a \',\' file (a spreadsheet\'s '
                  "export in a decimal-comma locale): export it with ';' as the field separator or '.' as the "
                  "decimal mark")


def _decimal_mark(data: bytes, delimiter: str) -> str:
    """',' for a ';' or tab file from a locale with a decimal comma: commas outnumber points in its first data
    (a majority, so that one stray byte does not turn every number of the file into text); else '.'."""
    return "," if delimiter != "," and data.count(b",") > data.count(b".") else "."


# ------------------------------------------------------------------------------------------ the scanner

_POW10 = np.array([float(10 ** k) for k in range(23)])  # all exact in float64


# what ``_parse_number`` made of a number: left to the reference path, converted exactly, or a long number: well
# formed but beyond the exact case, converted after the scan with the rest of its block (``_convert_long_numbers``)
_REFUSED, _EXACT, _LONG = 0, 1, 2
# the longest text of a long number (a 17-digit float with sign and exponent takes 24 bytes); a longer one, 400
# digits of damage, is left to the reference path (which reads it as ``float`` does)
LONG_NUMBER_BYTES = 64


# for ``_divide_pow10``: 5**k (k <= 23: below 2**54) and its bit length; 10**k as integers (k <= 18)
_POW5 = np.array([5 ** k for k in range(24)], dtype=np.int64)
_POW5_BITS = np.array([(5 ** k).bit_length() for k in range(24)], dtype=np.int64)
_POW10_INT = np.array([10 ** k for k in range(19)], dtype=np.int64)
_INT64_MAX = np.iinfo(np.int64).max
_MANT_DIGITS = 18  # significant digits of the mantissas ``_divide_pow10`` takes (below 10**18 < 2**63)


# for ``_eisel_lemire``: 10**e for e in _EL_MIN_E10.._EL_MAX_E10 as a 128-bit integer T (2**127 <= T < 2**128,
# truncated: the largest such T with T * 2**b <= 10**e) in two 64-bit halves, and its binary exponent b
_EL_MIN_E10, _EL_MAX_E10 = -342, 308  # beyond them an 18-digit number is below 2**-1074 or above the largest double


def _pow10_128(e: int) -> tuple[int, int]:
    """(T, b): 10**e = T * 2**b, rounded down to 128 significant bits (exact for 0 <= e <= 55)."""
    if e >= 0:
        bits = (10 ** e).bit_length()
        return (10 ** e << (128 - bits) if bits <= 128 else 10 ** e >> (bits - 128)), bits - 128
    d = 10 ** -e
    shift = 127 + d.bit_length()  # 2**shift // d lies in [2**127, 2**128): d is no power of two
    return (1 << shift) // d, -shift


_EL_POW10 = [_pow10_128(e) for e in range(_EL_MIN_E10, _EL_MAX_E10 + 1)]
_EL_HI = np.array([t >> 64 for t, _ in _EL_POW10], dtype=np.uint64)
_EL_LO = np.array([t & (2 ** 64 - 1) for t, _ in _EL_POW10], dtype=np.uint64)
_EL_BIN_EXP = np.array([b for _, b in _EL_POW10], dtype=np.int64)
del _EL_POW10
_U9_MASK, _U_ONE = np.uint64(0x1FF), np.uint64(1)
_U_ZERO, _U_THREE, _U_52, _U_63 = np.uint64(0), np.uint64(3), np.uint64(52), np.uint64(63)
_U_2_53, _U_52_MASK = np.uint64(1 << 53), np.uint64((1 << 52) - 1)


@njit(cache=True, inline="always")
def _bit_length(x):
    """The bits of ``x`` > 0 (as Python's ``int.bit_length``): one instruction (LLVM's ctlz)."""
    return 64 - leading_zeros(x)


@intrinsic
def _load_u64(typingctx, buf, at):
    """The 8 bytes ``buf[at:at + 8]`` of a uint8 array as one little-endian uint64 (an unaligned load; the
    caller makes sure that ``at + 8 <= len(buf)``). For a contiguous 1-d uint8 array only, on a little-endian
    machine (x86-64, AArch64)."""
    if sys.byteorder != "little" or not (isinstance(buf, types.Array) and buf.ndim == 1 and buf.layout == "C"
                                         and buf.dtype == types.uint8):
        return None  # no such signature: numba's typing error
    sig = types.uint64(buf, at)

    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        at64 = context.cast(builder, args[1], signature.args[1], types.intp)
        word = builder.bitcast(builder.gep(data, [at64]), ir.IntType(64).as_pointer())
        return builder.load(word, align=1)

    return sig, codegen


@intrinsic
def _eight_digits(typingctx, word):
    """(count, value) of the decimal digits that begin the 8 bytes of the uint64 ``word`` (little-endian: its
    lowest byte first), up to the first other byte: 0 to 8 digits converted at once, without a branch (SWAR, as
    in Lemire's fast_float ``parse_eight_digits``). A byte is a digit where its high nibble is 3 and its low
    nibble at most 9 (nibble-wise: no carry between bytes); the digits' low nibbles are shifted to the word's
    top (its last places) so that the bytes after them become zeros before them, and pairs, fours and eights
    of digits are combined by three multiplications. LLVM IR written here (an intrinsic, inlined as it is):
    as a numba function inlined at each of its uses it added 5 s to the scanners' compile time."""
    if word != types.uint64:
        return None
    sig = types.UniTuple(types.int64, 2)(types.uint64)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)

        def const(x):
            return ir.Constant(i64, x)

        w = args[0]
        low = builder.and_(w, const(0x0F0F0F0F0F0F0F0F))
        other = builder.or_(builder.xor(builder.and_(w, const(0xF0F0F0F0F0F0F0F0)), const(0x3030303030303030)),
                            builder.and_(builder.add(low, const(0x0606060606060606)), const(0xF0F0F0F0F0F0F0F0)))
        count = builder.lshr(builder.cttz(other, ir.Constant(ir.IntType(1), 0)), const(3))  # 8: all digits
        shift = builder.sub(const(64), builder.shl(count, const(3)))
        half = builder.lshr(shift, const(1))  # two shifts: one by 64 is undefined
        v = builder.shl(builder.shl(low, half), builder.sub(shift, half))
        v = builder.add(builder.mul(v, const(10)), builder.lshr(v, const(8)))
        pairs = const(0x000000FF000000FF)
        v = builder.lshr(builder.add(builder.mul(builder.and_(v, pairs), const(100 + (1000000 << 32))),
                                     builder.mul(builder.and_(builder.lshr(v, const(16)), pairs),
                                                 const(1 + (10000 << 32)))), const(32))
        return context.make_tuple(builder, signature.return_type, (count, v))

    return sig, codegen


@njit(cache=True, inline="always")
def _sixteen_digits(buf, q, n, mant):
    """``mant`` continued by up to 16 decimal digits at ``buf[q:n]``, read as two words (the second where the
    first is all digits): (mant, the position after them). pandas' 17-digit fractions are read 12 % faster than
    digit by digit (the scanner of 300 k such rows 26 -> 23 ms), a DAQ's 3 to 5 decimals 5 % slower (a word's
    latency costs more than a short loop): ``_scan_long_decimals`` only; nor the integer parts (one to three
    digits)."""
    if q + 16 <= n:
        count, value = _eight_digits(_load_u64(buf, q))
        mant = mant * _POW10_INT[count] + value
        q += count
        if count == 8:
            count, value = _eight_digits(_load_u64(buf, q))
            mant = mant * _POW10_INT[count] + value
            q += count
    return mant, q


@njit(cache=True)
def _divide_pow10(mant, k):
    """``mant / 10**k`` correctly rounded (to nearest, ties to even: as Python's ``float`` of the text), for
    0 < mant < 10**18 and 1 <= k <= 23, in exact integer arithmetic: mant / 10**k = (mant / 5**k) * 2**-k, the
    quotient q = floor(mant * 2**s / 5**k) taken to 54 or more bits by long division (``step`` bits a step, so
    that the remainder shifted stays below 2**63) with its remainder r; q's bits past the 53rd and r decide the
    rounding exactly, and the power of two is exact (the value is normal: at least 1e-23)."""
    d = _POW5[k]
    s = 54 + _POW5_BITS[k] - _bit_length(mant)
    if s < 0:
        s = 0
    q = mant // d
    r = mant - q * d
    step = 63 - _POW5_BITS[k]
    left = s
    while left > 0:
        t = min(step, left)
        r <<= t
        qt = r // d
        r -= qt * d
        q = (q << t) | qt
        left -= t
    drop = _bit_length(q) - 53  # q >= 2**53: at least 1
    m53 = q >> drop
    rest = q & ((1 << drop) - 1)
    half = 1 << (drop - 1)
    if rest > half or (rest == half and (r > 0 or (m53 & 1) == 1)):
        m53 += 1
        if m53 == 1 << 53:
            m53 >>= 1
            drop += 1
    return math.ldexp(float(m53), drop - s - k)


@intrinsic
def _mul_64x64(typingctx, a, b):
    """(high, low) 64-bit halves of the 128-bit product of the uint64s ``a`` and ``b``: LLVM's i128 multiply, one
    instruction on x86-64 and AArch64 (numba has no 128-bit integer type; from 32-bit halves it took four
    multiplications and their carries: the Eisel-Lemire conversion of pandas' 17-digit numbers ran 12 % slower)."""
    sig = types.UniTuple(types.uint64, 2)(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        i64, i128 = ir.IntType(64), ir.IntType(128)
        product = builder.mul(builder.zext(args[0], i128), builder.zext(args[1], i128))
        high = builder.trunc(builder.lshr(product, ir.Constant(i128, 64)), i64)
        return context.make_tuple(builder, signature.return_type, (high, builder.trunc(product, i64)))

    return sig, codegen


@njit(cache=True)
def _eisel_lemire(mant, e10):
    """``mant * 10**e10`` correctly rounded (to nearest, ties to even), for 0 < mant < 2**63 and _EL_MIN_E10 <=
    e10 <= _EL_MAX_E10; or -1.0 where it cannot decide, and where the result is subnormal or overflows: the
    caller then takes an exact method.

    The Eisel-Lemire algorithm (D. Lemire, "Number Parsing at a Gigabyte per Second", Software: Practice and
    Experience 51(8), 2021), as in Go's ``strconv.eiselLemire64``: the mantissa shifted to 64 bits times the
    high half of the truncated 128-bit 10**e10 (``_EL_HI``) gives the value's leading bits, too low by less than
    the mantissa (in units of the product's lowest bit). Where adding that could carry into the bits kept (they
    end in nine ones and the low half can overflow), the low half of 10**e10 is added in; where it still
    could, or where the product is exactly half way between two doubles (perhaps a tie, which needs the exact
    value), it gives up. Otherwise the 54 leading bits round correctly to 53 (a 54th bit of 1 rounds up: the
    value lies above the half way point)."""
    clz = 64 - _bit_length(mant)
    m = np.uint64(mant) << np.uint64(clz)
    i = e10 - _EL_MIN_E10
    x_hi, x_lo = _mul_64x64(m, _EL_HI[i])
    if x_hi & _U9_MASK == _U9_MASK and x_lo + m < m:
        y_hi, y_lo = _mul_64x64(m, _EL_LO[i])
        merged_lo = x_lo + y_hi
        if merged_lo < x_lo:
            x_hi += _U_ONE
        x_lo = merged_lo
        if x_hi & _U9_MASK == _U9_MASK and x_lo + _U_ONE == _U_ZERO and y_lo + m < m:
            return -1.0
    msb = x_hi >> _U_63
    m54 = x_hi >> (msb + np.uint64(9))  # the leading 54 bits
    if x_lo == _U_ZERO and x_hi & _U9_MASK == _U_ZERO and m54 & _U_THREE == _U_ONE:
        return -1.0
    m53 = (m54 + (m54 & _U_ONE)) >> _U_ONE
    e2 = np.int64(msb) + 138 + _EL_BIN_EXP[i] - clz  # value = m53 * 2**e2 (the product's 128 + 10 bits below m53)
    if m53 == _U_2_53:
        m53 >>= _U_ONE
        e2 += 1
    biased = e2 + 1075  # the double's exponent field (2**52 <= m53 < 2**53): 1..2046 for a normal one
    if biased < 1 or biased > 2046:
        return -1.0
    return np.uint64((np.uint64(biased) << _U_52) | (m53 & _U_52_MASK)).view(np.float64)  # (math.ldexp: 3x slower)


@njit(cache=True)
def _decimal_to_double(mant, e10):
    """``mant * 10**e10`` correctly rounded (as Python's ``float`` of the text), for 0 <= mant < 10**18: by
    ``_eisel_lemire``, and where it cannot decide by exact integer arithmetic (``_divide_pow10``, or an int64
    product converted); -1.0 where neither applies (a subnormal or overflowing value, a tie of over 18 digits
    or beyond 1e18: the caller leaves the text to the numpy cast)."""
    if mant == 0:
        return 0.0
    if e10 < _EL_MIN_E10 or e10 > _EL_MAX_E10:
        return -1.0
    v = _eisel_lemire(mant, e10)
    if v >= 0.0:
        return v
    if -23 <= e10 < 0:
        return _divide_pow10(mant, -e10)
    if 0 <= e10 <= 18 and mant <= _INT64_MAX // _POW10_INT[e10]:
        return float(mant * _POW10_INT[e10])  # an int64 to float64 conversion rounds correctly
    return -1.0


@njit(cache=True)
def _parse_number(buf, p, e, decimal):
    """A number at ``buf[p:e]`` in the form the reference path accepts (``_number_pattern``): (value, end, kind).

    ``_EXACT``: converted here, exactly rounded (up to 15 significant digits, a decimal exponent within 22:
    Clinger's exact case; up to 18 digits of a normal value: ``_decimal_to_double``); ``_LONG``: well formed
    but beyond those (more digits, an exponent of over 3 digits, a subnormal or overflowing value, a rare
    tie), its value left to ``_convert_long_numbers``; ``_REFUSED``: left to the reference path (a bare
    decimal mark, ``5.``; a mark or exponent without digits; over LONG_NUMBER_BYTES)."""
    begin = p
    neg = False
    if p < e and (buf[p] == 45 or buf[p] == 43):
        neg = buf[p] == 45
        p += 1
    start = p
    while p < e and buf[p] == 48:  # leading zeros are not significant
        p += 1
    first = p
    mant = 0
    wide = False  # more than _MANT_DIGITS significant digits: mant is not the number's (the numpy cast reads it)
    while p < e and 48 <= buf[p] <= 57:
        if mant < _POW10_INT[_MANT_DIGITS - 1]:
            mant = mant * 10 + (buf[p] - 48)
        else:
            wide = True
        p += 1
    digits = p - first
    seen = p > start
    frac = 0
    if p < e and buf[p] == decimal:
        p += 1
        first = p
        while p < e and 48 <= buf[p] <= 57:
            if mant < _POW10_INT[_MANT_DIGITS - 1]:
                mant = mant * 10 + (buf[p] - 48)
            else:
                wide = True
            p += 1
        frac = p - first
        if frac == 0:  # "5.": the reference path decides (for an ADC count it is a damaged last digit)
            return 0.0, p, _REFUSED
        digits += frac
        seen = True
    if not seen:
        return 0.0, p, _REFUSED
    exp = 0
    long_exponent = False
    if p < e and (buf[p] == 101 or buf[p] == 69):
        p += 1
        eneg = False
        if p < e and (buf[p] == 45 or buf[p] == 43):
            eneg = buf[p] == 45
            p += 1
        nexp = 0
        while p < e and 48 <= buf[p] <= 57:
            if nexp < 4:
                exp = exp * 10 + (buf[p] - 48)
            nexp += 1
            p += 1
        if nexp == 0:
            return 0.0, p, _REFUSED
        long_exponent = nexp > 3
        if eneg:
            exp = -exp
    e10 = exp - frac
    if digits > 15 or long_exponent or e10 > 22 or e10 < -22:
        # up to 18 significant digits (pandas' to_csv writes 17), a normal value: exact, compiled
        v = -1.0 if wide or long_exponent else _decimal_to_double(mant, e10)
        if v < 0.0:
            return 0.0, p, (_LONG if p - begin <= LONG_NUMBER_BYTES else _REFUSED)
        return (-v if neg else v), p, _EXACT
    v = float(mant)
    if e10 >= 0:
        v = v * _POW10[e10]
    else:
        v = v / _POW10[-e10]
    return (-v if neg else v), p, _EXACT


@njit(cache=True, inline="always")
def _plain_line(buf, pos, delimiter, slot, values, line, words=True):
    """The commonest line, read without any branch for the rarer forms: unsigned integers of at most 15
    digits (no leading zero) between delimiters, ended by LF or CRLF. Returns the position after the LF, or -1
    (the line is not in this form: the general scanner decides; what was written to ``values`` is then
    overwritten or never used)."""
    n = len(buf)
    ncols = len(slot)
    p = pos
    for col in range(ncols):
        q = p
        mant = 0
        if words and q + 8 <= n:  # an ADC count's digits at once (ADC logs 15 % faster; at most 8: the loop reads on)
            count, mant = _eight_digits(_load_u64(buf, q))
            q += count
        while q < n:
            digit = np.int64(buf[q]) - 48
            if digit < 0 or digit > 9:
                break
            mant = mant * 10 + digit
            q += 1
        width = q - p
        if width == 0 or width > 15 or q >= n or (width > 1 and buf[p] == 48):
            return -1
        if col + 1 < ncols:
            if buf[q] != delimiter:
                return -1
        elif buf[q] == 13:  # CRLF: the caller sees the CR before the returned position's LF
            if q + 1 >= n or buf[q + 1] != 10:
                return -1
            q += 1
        elif buf[q] != 10:
            return -1
        values[line, slot[col]] = float(mant)
        p = q + 1
    return p


@njit(cache=True, inline="always")
def _decimal_line(buf, pos, delimiter, decimal, slot, values, line, long_fractions=False):
    """The next commonest lines, a DAQ's physical units: plain decimal numbers (``[-]digits[<decimal>digits]``,
    at most 18 digits in all, leading zeros counted but those of a number below 1, ``0.000123``) between
    delimiters, ended by LF or CRLF. Returns the position after the LF, or -1 (the general scanner decides), as
    ``_plain_line`` does; a function of its own so that the integer lines of ADC logs keep their shorter loop
    (the two in one ran ADC logs 30 % slower).

    Exact as Python's ``float``: up to 15 digits the digits make an integer m < 10**15 < 2**53 and the point a
    power of ten 10**k with k <= 22, both exact in float64, so the one correctly rounded division m / 10**k is
    the correctly rounded value of the text (Clinger's exact case); "-0.0" gives -0.0, as ``float`` does. 16 to
    18 digits (pandas' ``to_csv`` of float64 writes 17): ``_decimal_to_double``."""
    n = len(buf)
    ncols = len(slot)
    p = pos
    for col in range(ncols):
        neg = p < n and buf[p] == 45
        q = p + 1 if neg else p
        start = q
        mant = 0
        while q < n:
            digit = np.int64(buf[q]) - 48
            if digit < 0 or digit > 9:
                break
            mant = mant * 10 + digit
            q += 1
        width = q - start
        if width == 0 or width > _MANT_DIGITS or q >= n:  # a longer integer part wraps mant (2**64 reads as 0)
            return -1
        if buf[q] == decimal:  # the fraction digits continue the integer; the point is a power of ten
            q += 1
            f = q
            if mant == 0:  # below 1 (pandas writes 0.0024434410620279845): its leading zeros are not digits of m
                while q < n and buf[q] == 48:
                    q += 1
                width = f - q  # (the fraction's digits are added below)
            if long_fractions:  # (a constant of the compiled scanner: DAQ decimals are read faster without)
                mant, q = _sixteen_digits(buf, q, n, mant)
            while q < n:  # (what is left of) the fraction
                digit = np.int64(buf[q]) - 48
                if digit < 0 or digit > 9:
                    break
                mant = mant * 10 + digit
                q += 1
            frac = q - f
            if frac == 0 or q >= n:  # "5." is left to the general scanner
                return -1
            width += frac
            if width <= 15 and frac <= 22:
                v = float(mant) / _POW10[frac]
            elif width <= _MANT_DIGITS:
                v = _decimal_to_double(mant, -frac)
                if v < 0.0:  # subnormal, or a rare tie: a long number, the general scanner's
                    return -1
            else:
                return -1
        elif width <= _MANT_DIGITS:
            v = float(mant)  # an int64 to float64 conversion rounds correctly
        else:
            return -1
        if col + 1 < ncols:
            if buf[q] != delimiter:
                return -1
        elif buf[q] == 13:  # CRLF: the caller sees the CR before the returned position's LF
            if q + 1 >= n or buf[q + 1] != 10:
                return -1
            q += 1
        elif buf[q] != 10:
            return -1
        values[line, slot[col]] = -v if neg else v
        p = q + 1
    return p


def _make_scan(decimals_first: bool, long_fractions: bool = False):
    """The scanner, compiled with the fast forms tried in the order a variant's lines take them: an ADC log's
    integer lines first, a physical-unit log's decimal lines first (both forms give the same values for a line
    both accept, so the order changes only the speed; a constant, so each compiled loop has one order only:
    a run-time choice slowed the integer lines by 15 %). ``long_fractions``: a decimal line's fraction is read
    by words (``_sixteen_digits``): pandas' 17-digit numbers faster, a DAQ's 3 to 5 decimals slower."""

    @njit(cache=True)
    def scan(buf, pos, delimiter, decimal, slot, values, flags, spans, flag_lines, odd, longs, lead, trail):
        return _scan_lines(buf, pos, delimiter, decimal, slot, values, flags, spans, flag_lines, odd, longs,
                           decimals_first, long_fractions, lead, trail)

    return scan


@njit(cache=True, inline="always")
def _scan_lines(buf, pos, delimiter, decimal, slot, values, flags, spans, flag_lines, odd, longs, decimals_first,
                long_fractions, lead, trail):
    """Split ``buf[pos:]`` (whole lines) into lines in one pass; parse those in the strict form into ``values``.

    ``flags[k]``: the repairs seen on line k, or ``_SLOW`` for a line the reference path must read.
    ``spans[k]``: the byte range of line k, written for those lines and the last one only (the others'
    memory is never touched). ``flag_lines[b]`` counts the lines with flag bit ``b`` (index 7: ``_SLOW``).
    A line with a repair among the bits ``odd`` (not the file's habit) is left to the reference path, and so is one
    whose field at position c has other than ``lead[c]`` spaces before its number or ``trail[c]`` after it (the
    recording's habit, ``_ChunkBuilder._spacing_habit``; ``_ANY_SPACES``: not checked).
    ``longs[k]``: (line, column, start, end) of the k-th long number (``_parse_number``) of the lines accepted,
    whose value ``_convert_long_numbers`` writes; a line with more than ``longs`` holds is left to the reference
    path. Stops at the end of ``buf`` or after ``len(flags)`` lines; returns (lines, position after them, long
    numbers)."""
    n = len(buf)
    ncols = len(slot)
    all_mapped = True  # every field is a column (no ignored extra column), without spaces: the plain form may apply
    for c in range(ncols):
        all_mapped = all_mapped and slot[c] >= 0 and lead[c] <= 0 and trail[c] <= 0
    capacity = len(flags)
    line = 0
    nlong = 0
    while pos < n and line < capacity:
        if all_mapped:
            if decimals_first:
                p = _decimal_line(buf, pos, delimiter, decimal, slot, values, line, long_fractions)
                if p < 0:  # (digit by digit: words in this rare fallback slowed the decimal lines by 2 %)
                    p = _plain_line(buf, pos, delimiter, slot, values, line, False)
            else:
                p = _plain_line(buf, pos, delimiter, slot, values, line)
                if p < 0:
                    p = _decimal_line(buf, pos, delimiter, decimal, slot, values, line, long_fractions)
            if p >= 0:
                if buf[p - 2] == 13:  # a CRLF line end (a digit precedes the LF of an LF one)
                    flags[line] = _CR
                    flag_lines[1] += 1
                else:
                    flags[line] = 0
                if p >= n:
                    spans[line, 0] = pos
                    spans[line, 1] = n
                pos = p
                line += 1
                continue
        p = pos
        fl = 0
        col = 0
        ok = True
        nlong_before = nlong  # the line's long numbers are taken back if it is left to the reference path
        while True:
            at_field = p
            while p < n and buf[p] == 32:
                p += 1
            spaces_before = p - at_field
            quoted = p < n and buf[p] == 34
            if quoted:
                p += 1
                fl |= 4
            if col >= ncols:  # one more field: only an empty trailing one is allowed
                ok = col == ncols and not quoted and (p == n or buf[p] == 10 or buf[p] == 13)
                if ok:
                    fl |= 8
            elif slot[col] < 0:  # an ignored column: any text without delimiters or quotes
                while p < n and buf[p] != delimiter and buf[p] != 34 and buf[p] != 13 and buf[p] != 10:
                    p += 1
            else:
                if p < n and buf[p] == 43:  # a '+': left to the reference path where odd
                    fl |= _PLUS
                # the common case first: a plain integer of at most 15 digits ended by a delimiter or line end
                q = p
                mant = 0
                while q < n and 48 <= buf[q] <= 57:
                    mant = mant * 10 + (buf[q] - 48)
                    q += 1
                if q > p and q - p <= 15 and (q == n or buf[q] == delimiter or buf[q] == 10) and (
                        buf[p] != 48 or q - p == 1):
                    values[line, slot[col]] = float(mant)
                    p = q
                else:
                    at = p
                    v, p, kind = _parse_number(buf, p, n, decimal)
                    if kind == _EXACT:
                        values[line, slot[col]] = v
                    elif kind == _LONG and nlong < len(longs):
                        longs[nlong, 0] = line
                        longs[nlong, 1] = slot[col]
                        longs[nlong, 2] = at
                        longs[nlong, 3] = p
                        nlong += 1
                    else:
                        ok = False
                    if spaces_before and lead[col] == _ANY_SPACES and buf[at] == 48 and q - at > 1:
                        ok = False  # "  0000": padding never writes a leading zero (``_padded_leading_zero``)
            if ok and quoted:
                ok = p < n and buf[p] == 34
                if ok:  # never step over a line end: the next line is its own
                    p += 1
            if not ok:
                break
            after_field = p
            while p < n and buf[p] == 32:
                p += 1
            spaces_after = p - after_field
            if col <= ncols and ((lead[col] != _ANY_SPACES and spaces_before != lead[col]) or (
                    trail[col] != _ANY_SPACES and spaces_after != trail[col])):
                ok = False  # not the recording's spacing (a digit damaged into a space?): the reference path judges
                break
            if col >= ncols or slot[col] >= 0:  # an ignored column's spaces are its text's, not a repair
                if spaces_before:
                    fl |= _SPACE
                if spaces_after:
                    fl |= _TRAIL_SPACE
            col += 1
            if p < n and buf[p] == delimiter and col <= ncols:
                p += 1
                continue
            if p < n and buf[p] == 13 and p + 1 < n and buf[p + 1] == 10:
                fl |= 2
                p += 1
            ok = (p == n or buf[p] == 10) and col >= ncols
            break
        if ok and (p - pos > MAX_LINE_BYTES or fl & odd):  # damage whatever it holds (the reference path says so)
            ok = False
        if ok:
            flags[line] = fl
            for b in _COUNTED_BITS:
                if fl & (1 << b):
                    flag_lines[b] += 1
        else:
            flags[line] = 128
            flag_lines[7] += 1
            nlong = nlong_before
            while p < n and buf[p] != 10:
                p += 1
        if not ok or p + 1 >= n:
            spans[line, 0] = pos
            spans[line, 1] = min(p + 1, n)
        pos = p + 1
        line += 1
    return line, min(pos, n), nlong


_scan = _make_scan(decimals_first=False)               # ADC counts
_scan_decimals_first = _make_scan(decimals_first=True)  # physical units
# physical units of 8 and more fraction digits (pandas' to_csv: 17 significant), read by words (``_long_fractions``)
_scan_long_decimals = _make_scan(decimals_first=True, long_fractions=True)
_LONG_FRACTION_DIGITS = 8


def _long_fractions(block: np.ndarray, decimal: str) -> bool:
    """Whether most of the first lines of ``block`` hold a number of ``_LONG_FRACTION_DIGITS`` fraction digits or
    more: ``_scan_long_decimals`` then reads them faster (the same values: it is a choice of speed only)."""
    lines = block[:4096].tobytes().split(b"\n")[:-1][:20]
    long_fraction = re.compile(re.escape(decimal.encode()) + rb"[0-9]{%d}" % _LONG_FRACTION_DIGITS)
    return 2 * sum(bool(long_fraction.search(line)) for line in lines) > len(lines)


@njit(cache=True)
def _gather_long_numbers(buf, longs, decimal, texts):
    """The text of each long number into its row of ``texts`` (zero-padded), a decimal comma made a point."""
    for k in range(len(longs)):
        at = longs[k, 2]
        for j in range(longs[k, 3] - at):
            c = buf[at + j]
            texts[k, j] = 46 if c == decimal else c


def _convert_long_numbers(block: np.ndarray, longs: np.ndarray, decimal: int, values: np.ndarray) -> None:
    """Write the value of each long number (``longs``: line, column, start, end) into ``values``: all of a block's in
    one step, exactly rounded, the same bits as Python's ``float`` of the text (what the reference path gives).
    numpy's cast of bytes to float64 reads each text with CPython's ``PyOS_string_to_double``, the conversion
    ``float`` uses; its texts are numbers in the reference path's grammar only (``_parse_number``), and
    ``tests/logs/test_fuzz_ingest.py`` compares the two bit for bit. A text beyond the largest double gives inf,
    as ``float`` does (the row checks judge it); CPython's parser raises the CPU's overflow flag for some
    (``999999999999999e310``: its scaling overflows), which numpy would report as a RuntimeWarning."""
    if len(longs) == 0:
        return
    width = int((longs[:, 3] - longs[:, 2]).max())
    texts = np.zeros((len(longs), width), dtype=np.uint8)
    _gather_long_numbers(block, longs, decimal, texts)
    with np.errstate(over="ignore"):
        values[longs[:, 0], longs[:, 1]] = texts.view(f"S{width}")[:, 0].astype(np.float64)


def scan_block(scan, block: np.ndarray, pos: int, delimiter: int, decimal: int, slot: np.ndarray, values: np.ndarray,
               flags: np.ndarray, spans: np.ndarray, flag_lines: np.ndarray, odd: int,
               long_capacity: int | None = None, spacing: tuple[np.ndarray, np.ndarray] | None = None
               ) -> tuple[int, int]:
    """``scan`` (``_scan`` or ``_scan_decimals_first``) of ``block`` from ``pos``, its long numbers converted: (lines,
    position after them). Room for ``long_capacity`` long numbers, by default one per 16 bytes (a 16-digit number
    and its delimiter take 17; a line with more, ``1e99,1e99,...``, goes to the reference path). ``spacing``: the
    spaces expected before and after each field (``_scan_lines``' ``lead``, ``trail``), by default any."""
    if long_capacity is None:
        long_capacity = (len(block) - pos) // 16 + 64
    longs = np.empty((long_capacity, 4), dtype=np.int32)
    if spacing is None:
        spacing = (np.full(len(slot) + 1, _ANY_SPACES, np.int64),) * 2
    n, end, nlong = scan(block, pos, delimiter, decimal, slot, values, flags, spans, flag_lines, odd, longs, *spacing)
    _convert_long_numbers(block, longs[:nlong], decimal, values)
    return n, end


# ------------------------------------------------------------------------------ the reference path

def parse_tokens(tokens: list[str], decimal: str = ".", counts: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Values and field states of text fields: the one definition of what a field means. ``counts``: the fields
    are ADC counts and ticks, integers: one that ends in a bare decimal mark (``1301.``) is not a number (a last
    digit damaged into the mark, or a stray comma in a decimal-comma file: kept, it was a count ten times too
    small), whereas ``13012.0`` is; nor is one with a '+' (``+0028``: a digit damaged into it; a negative count is out of range)."""
    pattern = _number_pattern(decimal)
    values = np.full(len(tokens), np.nan)
    state = np.zeros(len(tokens), dtype=np.uint8)
    for k, raw in enumerate(tokens):
        token = _unquote(raw)
        low = token.lower()
        if low in _MISSING_TOKENS:
            state[k] = MISSING
        elif low in _INF_TOKENS:
            values[k] = _INF_TOKENS[low]
        elif counts and (token.endswith(decimal) or token.startswith("+")):
            state[k] = NON_NUMERIC
        elif pattern.fullmatch(token):
            values[k] = float(token.replace(decimal, ".") if decimal != "." else token)
        else:
            state[k] = NON_NUMERIC
    return values, state


# a spreadsheet's error value in a row's first field (``#N/A``, ``#VALUE!``, ``#DIV/0!``...) begins the line with
# '#' yet is no comment (README: a comment is a line of text): the row is read, its field missing or non-numeric
_EXCEL_ERROR_FIRST = re.compile(r"#(N/A|VALUE!|DIV/0!|REF!|NAME\?|NUM!|NULL!|SPILL!|CALC!|GETTING_DATA)\s*(\W|$)")


def _is_data_row(text: str, fmt: LogFormat) -> bool:
    """Whether ``text`` holds as many fields as the header, all numbers (a data row, not a comment)."""
    try:
        fields = next(csv.reader([text], delimiter=fmt.delimiter, strict=True, skipinitialspace=True))
    except (csv.Error, StopIteration):
        return False
    if len(fields) != len(fmt.header):
        return False
    return bool(np.all(parse_tokens(fields, fmt.decimal)[1] == OK))


def _parse_line(raw: bytes, fmt: LogFormat) -> tuple[str, object]:
    """One line the scanner left alone: ('row', fields) | ('malformed', why) | ('remap', its LogFormat: a header
    in another column order) | ('blank'|'comment'|'header'|'sep',
    None)."""
    text = raw.decode("utf-8", errors="replace")
    if text.endswith("\r"):
        text = text[:-1]
    stripped = text.strip(" \t")
    if not stripped:
        return "blank", None
    if _EXCEL_SEPARATOR.fullmatch(text.strip(" ").encode()):  # Excel's, of a second export joined on (any delimiter)
        return "sep", None
    if stripped.startswith("#") and not _EXCEL_ERROR_FIRST.match(stripped):
        if _is_data_row(stripped[1:], fmt):  # a row commented out, or a first byte damaged into '#': not lost
            return "malformed", f"a data row behind '#' (commented out, or a damaged first byte): {text[:80]!r}"
        return "comment", None
    try:
        fields = next(csv.reader([text], delimiter=fmt.delimiter, strict=True, skipinitialspace=True))
    except (csv.Error, StopIteration) as exc:
        return "malformed", f"not a CSV line ({exc}): {text[:80]!r}"
    names = [_unquote(f) for f in fields]
    if names and names[-1] == "" and len(names) == len(fmt.header) + 1:
        names, fields = names[:-1], fields[:-1]
    if names == fmt.header:
        return "header", None
    remapped = _remapped_header(names, fmt) or _header_in_another_delimiter(text, fmt)
    if remapped is not None:
        return "remap", remapped
    if len(fields) != len(fmt.header):
        return "malformed", f"{len(fields)} fields where the header has {len(fmt.header)}: {text[:80]!r}"
    return "row", [fields[k] for k in fmt.field_of]


def _remapped_header(names: list[str], fmt: LogFormat, delimiter: str | None = None) -> LogFormat | None:
    """The format of a repeated header whose columns are another order (or other extra columns) of the same
    variant, or (``delimiter``) the header of the same variant in another delimiter (exports of two loggers
    joined), else None: the rows after it follow its own mapping (and delimiter: its decimal mark is found from
    the rows after it, ``_ChunkBuilder._remap``)."""
    if fmt.columns[0] not in names:  # fast: a data row never holds the tick's column name
        return None
    try:
        other = format_from_header(fmt.path, names, [], delimiter or fmt.delimiter, fmt.decimal)
    except IngestError:
        return None
    if other.extra_columns and (parse_tokens(other.extra_columns, fmt.decimal)[1] == OK).any():
        return None  # a name that is a number: a row cut off before the header, not its columns
    return other if other.variant == fmt.variant else None


def _header_in_another_delimiter(text: str, fmt: LogFormat) -> LogFormat | None:
    if fmt.columns[0] not in text:  # fast: a data row never holds the tick's column name
        return None
    for delimiter in _DELIMITERS:
        if delimiter != fmt.delimiter and delimiter in text:
            other = _remapped_header(_split_header(text, delimiter), fmt, delimiter)
            if other is not None:
                return other
    return None


# Rows ended by CR alone on one line: up to this many are lost line ends of a CRLF file (one deleted byte each: two
# adjacent ones are already two damages), quarantined as one malformed row; more are a CR-only section (an editor
# or a second logger's export in the classic Mac form, hundreds of rows): the file is rejected rather than those
# rows lost in one record
MAX_ROWS_GLUED_BY_CR = 3


def _rows_glued_by_cr(raw: bytes, fmt: LogFormat, line: int) -> int:
    """How many data rows ``raw`` (one line, its LF removed) holds between CRs alone; raises on a CR-only section.

    Every part is looked at, not the first ones only: the section's first part may be a damaged row, a repeated
    header, a comment or empty, and the rows behind it must not go unseen."""
    if b"\r" not in raw[:-1]:
        return 1
    return _count_cr_rows(raw.rstrip(b"\r").split(b"\r"), fmt, line, 0)


def _count_cr_rows(parts: list[bytes], fmt: LogFormat, line: int, rows: int) -> int:
    """``rows`` plus the data rows among ``parts`` (a line's parts between CRs); raises past MAX_ROWS_GLUED_BY_CR."""
    for part in parts:
        if _parse_line(part, fmt)[0] == "row":
            rows += 1
            if rows > MAX_ROWS_GLUED_BY_CR:
                raise IngestError(fmt.path, "lines end in CR only (classic Mac) from this line on (over "
                                  f"{MAX_ROWS_GLUED_BY_CR} rows between CRs on one line): convert the file to LF or "
                                  "CRLF line ends", line=line)
    return rows


class _CrRowsOfALongLine:
    """The rows between CRs alone of a line too long for a block, counted piece by piece as it is skipped (bounded
    memory) as ``_rows_glued_by_cr`` counts them in a whole line: a CR-only section is rejected wherever in the
    line its rows start, whatever the read blocks."""

    def __init__(self, fmt: LogFormat, line: int):
        self.fmt, self.line, self.carry, self.rows = fmt, line, b"", 0

    def feed(self, piece: bytes, last: bool) -> None:
        parts = (self.carry + piece).split(b"\r")
        self.carry = b"" if last else parts.pop()
        if len(self.carry) > MAX_LINE_BYTES:  # a part that long is no row: keep a stand-in, not its bytes
            self.carry = b"\0"
        if last and parts and parts[-1] == b"":
            parts.pop()
        self.rows = _count_cr_rows(parts, self.fmt, self.line, self.rows)


class _PaddedColumn(NamedTuple):
    """A column of the judged rows whose commonest field width (padding included) is a habit
    (``_ChunkBuilder._fixed_width``)."""
    width: int
    pads: tuple[list[int | None], list[int | None]]  # per side (before, after) and row; None: another width
    values: list[float | None]  # per row, of a field of any width (None: no number)

    def least(self, side: int) -> int:
        """The fewest spaces on ``side`` (0 before the number, 1 after) of the fields of the column's width."""
        return min(p for p in self.pads[side] if p is not None)


def _padding_varies(pads: list[int | None], others: list[int | None], values: list[float | None],
                    trailing: bool = False) -> bool:
    """Whether a column's padding on one side (``pads``, per judged row; None: a field of another width) changes
    as a format's does, not as damage does (the rule above ``_ChunkBuilder._fixed_width``): between two rows in a
    row, with the number's length (the other side's padding, ``others``, the same: `` 50   `` beside ``49    ``
    is a shift, no length's change), by less than a digit's loss would change the value (``_written_change``),
    and persisting on the row after. On the ``trailing`` side (a left-aligned ``%-8.3f``) the value cannot tell:
    a last digit damaged into a space moves it by less than a unit of that digit (``52.394`` -> ``52.39 ``), so
    there the old padding must also be held on the row before the change. One damaged row changes the padding
    twice, into the damage and back, and neither change has both sides held (review rev14j H1)."""
    for k in range(1, len(pads) - 1):
        before, now, a, b = pads[k - 1], pads[k], values[k - 1], values[k]
        if trailing and (k < 2 or pads[k - 2] != before):
            continue
        if (before is not None and now is not None and before != now and pads[k + 1] == now
                and others[k - 1] == others[k] and a is not None and b is not None and _written_change(a, b)):
            return True
    return False


def _written_change(a: float, b: float) -> bool:
    """Whether two rows in a row whose values are ``a`` and ``b`` and whose paddings differ can be a format's
    decade (or zero) crossed, not a digit damaged into a space: a number that lost its first digit moved by a
    unit of that digit's place or more, the place of the larger number's first digit (10**(its digits before
    the point - 1): " 1200" beside 21200, "  9999" beside 19992, " .499" beside 3.499, " 0.418" beside -0.418);
    a format's crossing moves it by under half that (9999 beside 10002; -0.123 beside 0.087; 9003 beside 13001,
    a channel's dip). A NaN or an infinity (MATLAB's ``     NaN``) crosses nothing."""
    if not (math.isfinite(a) and math.isfinite(b)):
        return False
    return abs(b - a) < 10.0 ** (len(str(int(max(abs(a), abs(b))))) - 1) / 2


class _ChunkBuilder:
    """Turns one block of lines into Chunks, the scanner's rows and the reference path's merged in order."""

    def __init__(self, fmt: LogFormat, notes: ReadNotes):
        self.fmt, self.notes = fmt, notes
        self.delimiter = ord(fmt.delimiter)
        self.decimal = ord(fmt.decimal)
        self.scan = _scan_decimals_first if fmt.variant == "physical" else _scan
        self.flag_lines = np.zeros(8, dtype=np.int64)  # the scanner's counts, per flag bit, over the whole file
        self.line = fmt.header_line + 1  # the file line of the next line read
        # the file's bytes at an offset (set by iter_csv), and the file offset of the block being read: what
        # follows a repeated header is read from the file, the same bytes whatever the block size
        self.peek = lambda offset, size: b""
        self.block_offset = 0
        self.odd: int | None = None  # the per-line repairs the file does not show as a habit (set on first read)
        # the recording's spacing habit (``_spacing_habit``), and the spaces the scanner expects from it
        self.spacing: tuple = ()
        self.spacing_arrays: tuple[np.ndarray, np.ndarray] | None = None
        self.header_text = b""

    def chunks(self, block: np.ndarray, cut_last: bool) -> Iterator[Chunk]:
        """The rows of ``block`` (whole lines, or one line without its end if ``cut_last``), in chunks of at
        most ``len(block) // 16 + 64`` lines (one chunk for a block of typical lines)."""
        if self.odd is None:
            before_rows = self.peek(0, self.fmt.data_offset)
            header = before_rows.rstrip(b"\n").rsplit(b"\n", 1)[-1]  # behind a 'sep=' line
            self._judge_habits(self.peek(self.fmt.data_offset, HABIT_SAMPLE_BYTES),
                               header[len(_UTF8_BOM):] if header.startswith(_UTF8_BOM) else header)
            if self.fmt.variant == "physical" and _long_fractions(block, self.fmt.decimal):
                self.scan = _scan_long_decimals
        pos = 0
        while pos < len(block):
            values, flags, spans = _scan_arrays((len(block) - pos) // 16 + 64)
            slow_before = self.flag_lines[7]
            n, end = scan_block(self.scan, block, pos, self.delimiter, self.decimal, self.fmt.slot, values, flags,
                                spans, self.flag_lines, self.odd, spacing=self.spacing_arrays)
            any_slow = self.flag_lines[7] > slow_before
            chunk, remap_at = self._chunk(block, self.line, cut_last and end == len(block), values[:n], flags[:n],
                                          spans, any_slow)
            if remap_at is None:
                pos, self.line = end, self.line + n
            else:  # a header of another column order: the lines after it are scanned again with its mapping
                pos, self.line = int(spans[remap_at, 1]), self.line + remap_at + 1
            del values, flags, spans  # (their memory serves the next scan where the chunk's reader drops it)
            yield chunk
            del chunk
        for bit in _COUNTED_BITS:
            self.notes.flag_lines[1 << bit] = int(self.flag_lines[bit])
        self.notes.slow_lines = int(self.flag_lines[7])

    def _chunk(self, block: np.ndarray, first_line: int, cut_last: bool, values: np.ndarray, flags: np.ndarray,
               spans: np.ndarray, any_slow: bool) -> tuple[Chunk, int | None]:
        """The chunk of the scanned lines, and the position of a header that changes the column mapping (the
        chunk then ends there), or None."""
        n = len(flags)
        lines = np.arange(first_line, first_line + n, dtype=np.int64)
        state = np.zeros((n, 4), dtype=np.uint8)
        malformed: list[tuple[int, str]] = []
        text: dict[tuple[int, int], str] = {}
        slow = np.flatnonzero(flags == _SLOW) if any_slow else np.zeros(0, dtype=np.int64)
        if cut_last and n and flags[n - 1] != _SLOW:
            slow = np.append(slow, n - 1)
        if len(slow) == 0:
            return Chunk(lines, values, state, text, malformed), None
        keep = np.ones(n, dtype=bool)
        headers: list[int] = []
        remap_at = None
        for k in slow.tolist():
            raw = block[spans[k, 0]:spans[k, 1]].tobytes().rstrip(b"\n")
            self.header_text = raw  # a repeated header's own text on its line (``_header_behind``, ``_header_after``)
            glued = _rows_glued_by_cr(raw, self.fmt, int(lines[k]))
            if len(raw) > MAX_LINE_BYTES:  # damage, as a line too long to be read in blocks is
                kind, content = "malformed", _LONG_LINE_AT_END if cut_last and k == n - 1 else _LONG_LINE
            elif glued > 1:
                kind, content = "malformed", (f"{glued} rows on one line between CRs alone (lost line ends?): "
                                              f"{raw[:80]!r}")
            else:
                kind, content = _parse_line(raw, self.fmt)
            if kind == "row" and raw[:1] in (_UTF8_BOM[:1], b"\x00"):
                kind, content = self._header_behind(raw, int(lines[k]), malformed, content)
            if kind == "malformed" and len(raw) <= MAX_LINE_BYTES:
                kind, content = self._header_after(raw, int(lines[k]), malformed, content)
            if kind in ("header", "remap") and self._new_recording(kind, content, raw, int(lines[k]),
                                                                    self.block_offset + int(spans[k, 1])):
                kind, remap_at = "header", k
                keep[k + 1:] = False  # read again with the new mapping or habits: their counts too
                self._uncount(flags[k + 1:])
            if cut_last and k == n - 1 and kind in ("row", "malformed") and content != _LONG_LINE_AT_END:
                kind, content = "malformed", f"last line has no line end (it may be cut off): {raw[:80]!r}"
            if kind == "row" and self._repairs_of(raw) & self.odd:
                kind, content = "malformed", (f"{self._odd_words(raw)} where the file's rows have none (a damaged "
                                              f"field?): {raw[:80]!r}")
            elif kind == "row" and (off := self._off_spacing(raw)):
                kind, content = "malformed", f"{off}: {raw[:80]!r}"
            if kind == "row":
                self._count_repairs(raw, int(lines[k]))
                v, s = parse_tokens(content, self.fmt.decimal, self.fmt.variant == "adc")
                values[k], state[k] = v, s
                for c in np.flatnonzero(s == NON_NUMERIC).tolist():
                    text[(k, c)] = content[c].strip(" \t")
                continue
            keep[k] = False
            if kind == "malformed":
                malformed.append((int(lines[k]), content))
            else:
                if kind == "header":
                    headers.append(k)
                self.notes.skip({"blank": "blank", "comment": "comment", "sep": "Excel 'sep=' (of exports joined?)",
                                 "header": "repeated header (logger restart: a new segment)"}[kind], int(lines[k]))
            if remap_at is not None:
                break
        restarts = [int(np.count_nonzero(keep[:k])) for k in headers]  # rows kept before each header
        if not keep.all():
            index = np.cumsum(keep) - 1  # row positions after dropping the non-rows
            text = {(int(index[r]), c): t for (r, c), t in text.items()}
            lines, values, state = lines[keep], values[keep], state[keep]
        return Chunk(lines, values, state, text, malformed, restarts), remap_at

    def _uncount(self, flags: np.ndarray) -> None:
        """Take back the scanner's counts of lines that will be scanned again."""
        fast = flags != _SLOW
        for bit in _COUNTED_BITS:
            self.flag_lines[bit] -= int(np.count_nonzero(fast & ((flags & (1 << bit)) != 0)))
        self.flag_lines[7] -= int(np.count_nonzero(~fast))

    def _field_spacing(self, body: bytes) -> list[tuple[str, str]]:
        """The whitespace before and after each field's text (outside and inside its quotes), as the scanner
        counts it: an empty field's is all before."""
        if body and b'"' not in body and b" " not in body and (self.fmt.delimiter == "\t" or b"\t" not in body):
            # the commonest line: no whitespace and no quotes, so csv would split at each delimiter, every field
            # bare (parsing the first 1000 rows for that was a fifth of a clean physical-unit log's ingest)
            return [("", "")] * (body.count(self.fmt.delimiter.encode()) + 1)
        return self._parsed_field_spacing(body)

    def _parsed_field_spacing(self, body: bytes) -> list[tuple[str, str]]:
        """``_field_spacing`` of any line, from its fields as ``csv`` splits them."""
        blank = " " if self.fmt.delimiter == "\t" else " \t"
        try:
            fields = next(csv.reader([body.decode("utf-8", errors="replace")], delimiter=self.fmt.delimiter))
        except (csv.Error, StopIteration):
            fields = body.decode("utf-8", errors="replace").split(self.fmt.delimiter)
        out = []
        for f in fields:
            lead, token, trail = _split_blank(f, blank)
            if len(token) >= 2 and token[0] == token[-1] == '"':
                inner_lead, _, inner_trail = _split_blank(token[1:-1], blank)
                lead, trail = lead + inner_lead, inner_trail + trail
            out.append((lead, trail))
        return out

    def _read_positions(self, count: int) -> list[int]:
        """The field positions whose spacing is judged: the columns read, and an empty field after the last."""
        return [k for k in range(count) if k >= len(self.fmt.slot) or self.fmt.slot[k] >= 0]

    def _repairs_of(self, raw: bytes) -> int:
        """The repair bits (``_SPACE``, ``_CR``, ``_QUOTE``, ``_TRAILING``, ``_TRAIL_SPACE``, ``_PLUS``, ``_TAB``) a
        line shows, as the scanner sets them (spaces and tabs only around the fields that are read: an ignored
        column's text, ``"heater on"``, is its own)."""
        body = raw[:-1] if raw.endswith(b"\r") else raw
        if not any(c in body for c in (b" ", b"\t", b'"', b"+")) and not body.endswith(self.fmt.delimiter.encode()):
            return 0 if body is raw else _CR  # the commonest row: no repair but perhaps its CRLF line end
        return self._parsed_repairs_of(raw)

    def _parsed_repairs_of(self, raw: bytes) -> int:
        """``_repairs_of`` of any line, each repair looked for."""
        delimiter = self.fmt.delimiter.encode()
        body = raw[:-1] if raw.endswith(b"\r") else raw
        lead = trail = tab = False
        if b" " in body or b"\t" in body:
            spacing = self._field_spacing(body)
            for k in self._read_positions(len(spacing)):
                before, after = spacing[k]
                lead, trail = lead or " " in before, trail or " " in after
                tab = tab or "\t" in before + after
        seen = [lead, body is not raw, b'"' in body,
                body.rstrip(b" \t").endswith(delimiter) and body.count(delimiter) >= len(self.fmt.header),
                self.fmt.variant == "physical" and self._in_read_fields(body, "+", leading=True),
                self.fmt.delimiter != "\t" and tab, trail]
        return sum(1 << bit for bit, found in enumerate(seen) if found)

    def _in_read_fields(self, body: bytes, char: str, leading: bool = False) -> bool:
        """Whether ``char`` is in (``leading``: begins, after spaces and quotes) a field that is read (an ignored
        column's text, ``"heater on"``, is its own)."""
        if char.encode() not in body:
            return False
        if (self.fmt.slot >= 0).all() and not leading:
            return True
        try:
            fields = next(csv.reader([body.decode("utf-8", errors="replace")], delimiter=self.fmt.delimiter))
        except (csv.Error, StopIteration):
            return True
        read = [fields[k] for k in range(len(fields)) if k >= len(self.fmt.slot) or self.fmt.slot[k] >= 0]
        if leading:  # before a number only ('+nan', '+inf' are their own tokens)
            return any(f.strip(' "')[:1] == char and f.strip(' "')[1:2] in "0123456789.," for f in read)
        return any(char in f for f in read)

    def _new_recording(self, kind: str, content: object, raw: bytes, line: int, after: int) -> bool:
        """A repeated header (``kind`` "header", or "remap": ``content`` its LogFormat) starts a recording, perhaps
        another logger's export joined on (``after``: the file offset behind it): its column mapping and delimiter
        are taken, and its per-line repair habits judged afresh on its own first rows. Whether the lines after it
        must be read again (a new mapping, or other habits)."""
        if kind == "remap":
            self._remap(content, line, self.peek(after, 65536))
        habits = self.odd, self.spacing
        self._judge_habits(self.peek(after, HABIT_SAMPLE_BYTES), self.header_text)
        if (self.odd, self.spacing) != habits:
            self.notes.repair("per-line repair habits judged afresh after a repeated header", line)
        return kind == "remap" or (self.odd, self.spacing) != habits

    def _judge_habits(self, sample: bytes, header: bytes | None) -> None:
        """Judge the recording's habits on its header line (``header``, None where it is not shown whole) and first
        rows (up to HABIT_ROWS, read from the file, so the same in any read blocks; up to the next header: a second
        export joined on is judged by its own rows): ``self.odd``, the per-line repairs that could hide damage and
        that it does not show as a habit, and ``self.spacing``, its spacing."""
        lines = [] if header is None else [header.rstrip(b"\r")]
        tick_name = self.fmt.columns[0].encode()
        for r in sample.split(b"\n")[:-1][:HABIT_ROWS]:
            if tick_name in r and not r.lstrip(b" \t").startswith(b"#"):  # a header: the next recording's rows
                break
            if r.strip(b" \t\r"):
                lines.append(r)
        self.odd = self._odd_repairs(lines, header)
        self.spacing = self._spacing_habit(lines, header)
        self.spacing_arrays = tuple(np.array([_scanner_spaces(habit[side]) for habit in self.spacing], np.int64)
                                    for side in (0, 1))

    @staticmethod
    def _is_habit(shown: int, lines: int) -> bool:
        """Whether a repair (or spacing) that ``shown`` of the ``lines`` judged show is the recording's habit."""
        return shown >= HABIT_MIN_LINES and shown >= HABIT_SHARE * lines

    def _odd_repairs(self, lines: list[bytes], header: bytes | None) -> int:
        """The per-line repairs that could hide damage (a '+', the last digit damaged into a delimiter:
        ``12,10012,20012,1301,``) that the recording's header and first rows (``lines``) do not show as a habit
        (``_is_habit``; the header counts where it ends in a delimiter). A line with one of these is quarantined,
        not repaired."""
        rows = lines[1:] if header is not None else lines
        odd = _PLUS if self.fmt.variant == "adc" else 0  # a count is written unsigned: '+0028' is damage (non-numeric)
        repairs = [self._repairs_of(r) for r in rows]  # once per row (it was once per row and bit: a third of ingest)
        header_trailing = header is not None and header.rstrip(b"\r \t").endswith(self.fmt.delimiter.encode())
        for bit in (_TRAILING,) + ((_PLUS,) if self.fmt.variant == "physical" else ()):
            shown = sum(bool(rep & bit) for rep in repairs) + (bit == _TRAILING and header_trailing)
            if not self._is_habit(shown, len(lines)):
                odd |= bit
        return odd

    def _spacing_habit(self, lines: list[bytes], header: bytes | None) -> tuple:
        """Per field position (the header's fields and an empty one after them): the whitespace texts allowed
        before and after the field's number, each a frozenset, or None (any: fixed-width columns pad numbers to a
        width on that side, ``_fixed_width``; an ignored column's text). Allowed: the texts the header and first rows (``lines``)
        show as a habit (``_is_habit``: ``", "``, one space before each number but the first); "" where none is.
        A row with another spacing (``23, 10023, 20023, 1302 ``, ``30,\t10030,\t20030,\t\t3030``: a digit
        damaged into a space or tab) is quarantined (``_off_spacing``)."""
        positions = len(self.fmt.header) + 1
        rows = lines[1:] if header is not None else lines
        fixed = self._fixed_width(rows)  # any padding allowed on a fixed-width column's padded side
        shown: list[tuple[dict, dict]] = [({}, {}) for _ in range(positions)]
        # counted per spacing pattern: most lines share one (the habit's)
        patterns = Counter(tuple(self._field_spacing(line.rstrip(b"\r"))) for line in lines)
        for spacing, lines_with_it in patterns.items():
            for k, (before, after) in enumerate(spacing[:positions]):
                shown[k][0][before] = shown[k][0].get(before, 0) + lines_with_it
                shown[k][1][after] = shown[k][1].get(after, 0) + lines_with_it
        habit = []
        for k in range(positions):
            if k not in self._read_positions(positions):
                habit.append((None, None))
                continue
            allowed = []
            for side, counts in enumerate(shown[k]):
                total = sum(counts.values())
                texts = frozenset(t for t, n in counts.items() if self._is_habit(n, total))
                allowed.append(None if k < len(fixed) and fixed[k][side] else texts or frozenset({""}))
            habit.append(tuple(allowed))
        return tuple(habit)

    def _off_spacing(self, raw: bytes) -> str:
        """What in a row's spacing is not the recording's habit (``_spacing_habit``), or "" where it is all."""
        body = raw[:-1] if raw.endswith(b"\r") else raw
        spacing = self._field_spacing(body)
        names = [*self.fmt.header, "(after the last field)"]
        for k in self._read_positions(min(len(spacing), len(self.spacing))):
            for side, text, allowed in (("before", spacing[k][0], self.spacing[k][0]),
                                        ("after", spacing[k][1], self.spacing[k][1])):
                if allowed is not None and text not in allowed:
                    habit = " or ".join(_blank_words(t, "none") for t in sorted(allowed))
                    return (f"{_blank_words(text, 'no space')} {side} {names[k]} where the recording's rows have "
                            f"{habit} (a digit damaged into a space or tab?)")
        if (k := self._padded_leading_zero(body, spacing)) is not None:
            return (f"a number padded with spaces and a leading zero in {names[k]} (no format writes one: a digit "
                    f"damaged into a space?)")
        return ""

    def _padded_leading_zero(self, body: bytes, spacing: list[tuple[str, str]]) -> int | None:
        """The first read field of a fixed-width column (any padding before it, ``_fixed_width``) whose number has
        spaces before it and begins with a zero before a digit (``  0000``: printf's space padding never writes a
        leading zero, ``     0`` it does; the first digit of 20000 damaged into a space), or None. The scanner
        leaves such a field to this reference path (``_scan_lines``)."""
        if b" 0" not in body and b' "0' not in body:  # the commonest row: no padded zero
            return None
        try:
            fields = next(csv.reader([body.decode("utf-8", errors="replace")], delimiter=self.fmt.delimiter))
        except (csv.Error, StopIteration):
            fields = body.decode("utf-8", errors="replace").split(self.fmt.delimiter)
        for k in self._read_positions(min(len(fields), len(spacing), len(self.spacing), len(self.fmt.header))):
            if self.spacing[k][0] is None and " " in spacing[k][0] and re.match(r'[ \t"]*0[0-9]', fields[k]):
                return k
        return None

    # ---- fixed-width columns: what a format's padding does, and what damage does (one place for the rule) ----
    # A format (printf "%6d", "%8.3f", dtostrf(x, 8, 3), a tick "%8lu") pads a number to one field width, so its
    # padding changes where the number's length does: where the value crosses a decade or zero. There the value
    # moves by the column's row-to-row change, and the new padding persists on the rows that follow. A digit
    # damaged into a space changes ONE row's value by at least one unit of the damaged digit's place (the first
    # digit of an n-digit number: by 10**(n-1) or more; the last: by about 90 % of it), and the next row has the
    # old padding again. So a change of padding between two rows is a format's (``_padding_varies``) where
    # (i) the number's length changes with it (the other side's padding stays), (ii) the value moves by under half
    # the place of the larger number's first digit (``_written_change``: what no digit's loss can do, whatever
    # the column's usual change; across zero, below a decade and in a one-digit integer part too), and (iii) the
    # new padding persists on the next row (one crossing is enough); on the trailing side, where a last digit's
    # loss moves the value by less than (ii) sees, the old padding is held on the row before too (rev14j H1).
    # A column is fixed-width on a side where its fields have one width as a habit and (a) its padding changes
    # so, or (b) it is the line's first field padded at the line start (no separator comes before it: its spaces
    # are a format's), or (c) its padding never changes but goes beyond the separator's spaces (the ", " one
    # every read field after the first shows, SEPARATOR_SPACES at most) and its width, with or without them, is
    # that of a read column shown by (a) or (b) (``%6d, %6d``: ``     7,  30000``). The separator's spaces are no
    # padding: ``%6lu, %u`` and ``%6lu,%6u`` write `` 21200`` alike, so such a column keeps its exact habit (a row
    # that cannot be shown whole is never kept). A still signal over the judged rows shows no crossing (a known
    # limit: README).

    def _fixed_width(self, rows: list[bytes]) -> list[tuple[bool, bool]]:
        """Per column: whether its numbers are padded to one width before them (right-aligned: ``printf("%6d")``,
        a tick ``%8lu``, ``dtostrf(x, 8, 3)``, MATLAB's ``%8.4f``) and after them (left-aligned, ``%-6d``), judged
        on the ``rows`` by the rule above: any padding is then allowed on that side for the whole file."""
        if not any(b" " in r for r in rows):  # padding is spaces: none, no padded row (the commonest case)
            return [(False, False)] * len(self.fmt.header)
        delimiter = self.fmt.delimiter.encode()
        split = [r.rstrip(b"\r").split(delimiter) for r in rows]
        columns = {c: column for c in self._read_positions(len(self.fmt.header))  # read ones: a text's are its own
                   if (column := self._padded_column(split, c, len(rows))) is not None}
        # the separator's spaces: "," or ", " (Arduino's, Python's ", ".join), those every read field after the
        # first shows; more are a format's padding ("%6d, %6d": "  30000" everywhere)
        separator = min([SEPARATOR_SPACES] + [column.least(0) for c, column in columns.items() if c > 0])
        fixed = {c: [_padding_varies(column.pads[side], column.pads[1 - side], column.values, side == 1) for side in (0, 1)]
                 for c, column in columns.items()}
        if 0 in columns and columns[0].least(0) >= 1:  # (b)
            fixed[0][0] = True
        for side in (0, 1):
            spaces = {c: separator if side == 0 and c > 0 else 0 for c in columns}  # the separator's, on this side
            widths = {c: {column.width, column.width - spaces[c]} for c, column in columns.items()}
            formats = [c for c in columns if fixed[c][side]]
            for c, column in columns.items():
                fixed[c][side] = fixed[c][side] or column.least(side) > spaces[c] and any(  # (c)
                    widths[c] & widths[f] for f in formats if f != c)
        return [tuple(fixed[c]) if c in fixed else (False, False) for c in range(len(self.fmt.header))]

    def _padded_column(self, split: list[list[bytes]], c: int, rows: int) -> _PaddedColumn | None:
        """Column ``c`` of the judged rows (``split``) where its commonest field width is a habit, else None."""
        fields = [f[c] if len(f) > c and f[c].strip(b" ") and b" " not in f[c].strip(b" ") else None for f in split]
        widths = Counter(len(f) for f in fields if f is not None)
        if not widths:
            return None
        width, count = widths.most_common(1)[0]
        if not self._is_habit(count, rows):
            return None
        same = [f if f is not None and len(f) == width else None for f in fields]
        pads = ([None if f is None else len(f) - len(f.lstrip(b" ")) for f in same],
                [None if f is None else len(f) - len(f.rstrip(b" ")) for f in same])
        values = []  # of every field (a neighbour's number may be wider than the commonest width)
        for number in (None if f is None else f.strip(b" ") for f in fields):
            try:
                values.append(None if number is None else float(number.replace(self.fmt.decimal.encode(), b".")))
            except ValueError:
                values.append(None)
        return _PaddedColumn(width, pads, values)

    def _odd_words(self, raw: bytes) -> str:
        bits = self._repairs_of(raw) & self.odd
        return " and ".join(words for bit, words in ((_TRAILING, "a trailing delimiter"), (_PLUS, "a '+' sign"))
                            if bits & bit)

    def _count_repairs(self, raw: bytes, line: int) -> None:
        """The repairs of a row the reference path read, counted as the scanner counts its own (a line with
        the same habits gives the same warnings on either path)."""
        seen = self._repairs_of(raw)
        for bit in _COUNTED_BITS:
            self.flag_lines[bit] += bool(seen & (1 << bit))
        if seen & _TAB:
            self.notes.repair("tabs around fields stripped", line)

    def _remap(self, other: LogFormat, line: int, after: bytes) -> None:
        """Take the column mapping of a repeated header in another column order or delimiter (the variant is the
        same); ``after``: the first bytes after it, which show its decimal mark."""
        shown = other.delimiter.join(other.header)[:80]
        if other.delimiter == self.fmt.delimiter:
            self.notes.repair(f"a repeated header in another column order ({shown}) read with its own mapping", line)
        else:
            other.decimal = _decimal_mark(after, other.delimiter)
            self.notes.repair(f"a repeated header with the delimiter {other.delimiter!r} ({shown}): the rows after it "
                              f"read with it (decimal mark {other.decimal!r})", line)
        self.fmt.header, self.fmt.slot, self.fmt.extra_columns = other.header, other.slot, other.extra_columns
        self.fmt.delimiter, self.fmt.decimal = other.delimiter, other.decimal
        self.delimiter, self.decimal = ord(other.delimiter), ord(other.decimal)

    def _header_after(self, raw: bytes, line: int, malformed: list[tuple[int, str]],
                      why: object) -> tuple[str, object]:
        """A repeated header at the end of a line cut off (power lost mid-line, the logger restarted and wrote its
        header on the same line): the cut-off row is quarantined, the header starts the new recording; else
        the line stays malformed. The header may be in another column order (exports joined), its first name
        quoted: it is looked for from each place a column name starts, the first (the longest rest of the line)
        first."""
        at = _header_start(raw, self.fmt)
        if at is None:
            return "malformed", why
        self.header_text = raw[at:]
        malformed.append((line, f"a row cut off by a repeated header on its line (a logger restarted after "
                                f"a power loss?): {raw[:at][:80]!r}"))
        return _parse_line(raw[at:], self.fmt)

    def _header_behind(self, raw: bytes, line: int, malformed: list[tuple[int, str]],
                       fields: object) -> tuple[str, object]:
        """'header' for a repeated header behind bytes that explain it, else 'row' (the line stays a row with a
        field that is not a number: such bytes before a data row are damage). Exports joined (``cat a.csv
        b.csv``) put a UTF-8 byte-order mark before the second header: removed with a warning. A logger that lost
        power in a zero-filled (preallocated) file and restarted after it puts NUL bytes before its new header:
        they are quarantined, one malformed row (whatever rows they replaced are lost), and the header starts
        the new recording (its counter from 0 was otherwise quarantined, row by row, as out of order)."""
        if raw.startswith(_UTF8_BOM):
            behind = _parse_line(raw[len(_UTF8_BOM):], self.fmt)
            if behind[0] in ("header", "remap"):
                self.notes.repair("UTF-8 byte-order mark inside the file (exports joined?) removed", line)
                self.header_text = raw[len(_UTF8_BOM):]
                return behind
        header = raw.lstrip(b"\x00")
        if len(header) < len(raw):
            behind = _parse_line(header, self.fmt)
            if behind[0] in ("header", "remap"):
                self.header_text = header
                malformed.append((line, f"{len(raw) - len(header)} NUL bytes before a repeated header (a logger "
                                        "restarted after a power loss in a zero-filled file?)"))
                return behind
        return "row", fields


def _header_windows(raw: bytes, fmt: LogFormat) -> list[tuple[int, int]] | None:
    """The places a repeated header can start on a line without quotes, one window ``lo < at <= hi`` per delimiter
    the line could be read in (the file's, and another one it holds: ``_header_in_another_delimiter``): the rest of
    the line from ``at`` holds each of the variant's column names as a whole field at most once (a name twice is a
    repeated column: no header, ``format_from_header``), and all but one of them (the first field, cut, may be the
    last). Every other place is no header, so a line of repeated names (damage) is not parsed once per name
    (quadratic in its length). None for a line with a quote: where its fields start is the csv module's to say."""
    if b'"' in raw:
        return None
    body = raw[:-1] if raw.endswith(b"\r") else raw  # ``_parse_line`` drops the line's last CR
    windows = []
    for delimiter in _DELIMITERS:
        if delimiter != fmt.delimiter and delimiter.encode() not in body:
            continue
        starts: dict[str, list[int]] = {c: [] for c in fmt.columns}  # where each column's whole fields start
        at = 0
        for text in body.split(delimiter.encode()):
            name = text.decode("utf-8", errors="replace").strip(" \t")
            if name in starts:
                starts[name].append(at)
            at += len(text) + 1
        twice = [places[-2] for places in starts.values() if len(places) >= 2]
        lasts = sorted(places[-1] if places else -1 for places in starts.values())
        windows.append((max(twice, default=-1), lasts[1]))
    return windows


def header_starts(raw: bytes, names: set[str]) -> list[int]:
    """Where on a line a header could start behind a row cut off: each place one of ``names`` starts (with the quote
    before it, if any), after the line's first byte, in order."""
    starts = set()
    for name in names:
        if name:
            at = raw.find(name.encode(), 1)
            while at > 0:
                starts.add(at - 1 if raw[at - 1:at] == b'"' and at > 1 else at)
                at = raw.find(name.encode(), at + 1)
    return sorted(starts)



# The read buffer of the last file, kept for the next one: a new buffer is zeroed page by page when it is made,
# which cost a 5-minute log (300 k rows, one 8 MB block) a sixth of its ingest time, and a stage reads its logs
# one after the other. At most one is kept (bounded memory); a reader that finds none (the first file, or two
# files read at once) makes its own.
_SPARE_BUFFER: list[bytearray] = []
# the memory of the last scan's ``values``, ``flags`` and ``spans`` (``_scan_arrays``), for one block at most
_SPARE_SCAN: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
_MAX_SPARE_LINES = BLOCK_BYTES // 16 + 64


def _count_of_unheld() -> int:
    """``sys.getrefcount`` of an array that only a local name holds (2 in CPython 3.11: the name and the call's
    argument; measured rather than assumed, as later versions count borrowed references differently)."""
    memory = np.empty(1)
    return sys.getrefcount(memory)


_UNHELD = _count_of_unheld()


def _scan_arrays(capacity: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``values`` (column-major: each column contiguous for the column-wise checks and conversions), ``flags`` and
    ``spans`` for a scan of ``capacity`` lines, in the memory of the scan before where nothing holds it any more
    (no chunk, no kept rows that are views of it: their reference counts say so), else in new memory. New
    memory is faulted in and zeroed by the kernel as it is first written: 3-4 ms of a 300 k-row log of pandas'
    to_csv or a DAQ's decimals, whose scan takes 15-25 ms."""
    memory = None
    if _SPARE_SCAN:
        memory, flags, spans = _SPARE_SCAN.pop()
        # a view of the memory (values[:n], a kept column) is one reference more
        if not (len(flags) >= capacity and sys.getrefcount(memory) == _UNHELD and sys.getrefcount(flags) == _UNHELD
                and sys.getrefcount(spans) == _UNHELD):
            memory = None
    if memory is None:
        memory, flags, spans = np.empty(4 * capacity), np.empty(capacity, np.uint8), np.empty((capacity, 2), np.int64)
    if len(flags) <= _MAX_SPARE_LINES:
        _SPARE_SCAN[:] = [(memory, flags, spans)]
    return memory[:4 * capacity].reshape(4, capacity).T, flags[:capacity], spans[:capacity]


def _scanner_spaces(allowed: frozenset | None) -> int:
    """The spaces the scanner expects at a field's place (``_scan_lines``' ``lead``, ``trail``) for the whitespace
    ``allowed`` there (``_ChunkBuilder._spacing_habit``)."""
    if allowed is None:
        return _ANY_SPACES
    only = next(iter(allowed))
    return len(only) if len(allowed) == 1 and set(only) <= {" "} else _SPACES_SLOW


def _blank_words(text: str, empty: str) -> str:
    """Whitespace in words: "a space", "2 tabs", "a space and a tab"."""
    if not text:
        return empty
    if len(set(text)) == 1:
        name = "space" if text[0] == " " else "tab"
        return f"a {name}" if len(text) == 1 else f"{len(text)} {name}s"
    return f"{text!r} (spaces and tabs)"


def _split_blank(text: str, blank: str) -> tuple[str, str, str]:
    """(whitespace before, the text between, whitespace after); all of a blank text is before."""
    token = text.strip(blank)
    lead = len(text) - len(text.lstrip(blank))
    return text[:lead], token, text[lead + len(token):]


def _header_start(raw: bytes, fmt: LogFormat) -> int | None:
    """Where on a line a repeated header (of ``fmt``'s, or of its variant in another column order or delimiter)
    starts after a row cut off, or None. Looked for from each place a column name starts, the first (the longest
    rest of the line) first, only where one can start (``_header_windows``)."""
    windows = _header_windows(raw, fmt)
    for at in header_starts(raw, {*fmt.header, *fmt.columns}):
        if windows is not None and not any(lo < at <= hi for lo, hi in windows):
            continue  # no header can start there (a line of repeated names: all but the last header's places)
        if _parse_line(raw[at:], fmt)[0] in ("header", "remap"):
            return at
    return None


_MAX_SPARE_BYTES = BLOCK_BYTES + 2 * MAX_LINE_BYTES


def _take_buffer(size: int) -> bytearray:
    if _SPARE_BUFFER and len(_SPARE_BUFFER[-1]) >= size:
        return _SPARE_BUFFER.pop()
    return bytearray(size)


def _keep_buffer(buffer: bytearray) -> None:
    if len(buffer) <= _MAX_SPARE_BYTES and (not _SPARE_BUFFER or len(buffer) > len(_SPARE_BUFFER[0])):
        _SPARE_BUFFER[:] = [buffer]


class _LineBlocks:
    """Blocks of whole lines of an open file, read into one reused buffer (no copy per block beyond the read).

    Iterating gives (block, its last line lacks its line end, None) or, for a line too long to be one (a lost
    line end), (an empty block, False, what it was); a block is a view of the buffer, valid until the next
    one is asked for (and never after the iteration: the buffer then serves the next file)."""

    def __init__(self, f, size_bytes: int):
        """``size_bytes``: what is left of the file to read (a file that turns out longer is read on)."""
        self.f = f
        # a short log is read in one block, into a buffer no larger than it
        self.read_bytes = max(1, min(BLOCK_BYTES, size_bytes + 1))  # +1: the read that finds the end
        room = MAX_LINE_BYTES if self.read_bytes == BLOCK_BYTES else 0  # for a read after a partial line kept
        self.buffer = _take_buffer(self.read_bytes + room)
        self.offset = 0  # the file offset of the block last given
        self.long_line = lambda: None  # the watcher of a line too long for a block (set by iter_csv)

    def _room(self, have: int) -> memoryview:
        """Space for one more read after the ``have`` bytes kept at the front (a partial line)."""
        if len(self.buffer) < have + self.read_bytes:  # a new buffer: a view of the old one may still be alive
            bigger = bytearray(have + self.read_bytes)
            bigger[:have] = self.buffer[:have]
            self.buffer = bigger
        return memoryview(self.buffer)[have:have + self.read_bytes]

    def __iter__(self) -> Iterator[tuple[np.ndarray, bool, str | None]]:
        try:
            yield from self._blocks()
        finally:
            _keep_buffer(self.buffer)

    def _blocks(self) -> Iterator[tuple[np.ndarray, bool, str | None]]:
        have = 0
        while True:
            got = self.f.readinto(self._room(have))
            if not got:
                break
            end = have + got
            cut = self.buffer.rfind(b"\n", 0, end) + 1
            if cut == 0:  # no line end yet: a long line so far; over MAX_LINE_BYTES it is damage
                if end > MAX_LINE_BYTES:
                    watch = self.long_line()
                    watch.feed(bytes(self.buffer[:end]), False)
                    why, found = self._skip_long_line(end, watch)
                    yield _EMPTY_BLOCK, False, why
                    if found is None:
                        return
                    self.buffer[:len(found)] = found
                    have = len(found)
                    continue
                have = end
                continue
            block = np.frombuffer(self.buffer, dtype=np.uint8, count=cut)
            self.offset = self.f.tell() - end  # the buffer holds the file's bytes up to where it was read
            yield block, False, None
            rest = bytes(self.buffer[cut:end])  # the partial last line goes to the front
            self.buffer[:len(rest)] = rest
            have = len(rest)
        if have:  # after a long line skipped, the bytes kept may end in a line end: then no line is cut
            self.offset = self.f.tell() - have
            yield np.frombuffer(self.buffer, dtype=np.uint8, count=have), self.buffer[have - 1] != 10, None

    def _skip_long_line(self, skipped: int, watch: _CrRowsOfALongLine) -> tuple[str, bytes | None]:
        """Read on to the next line end: (what the line was, the bytes after it, or None at the end of file)."""
        while True:
            data = self.f.read(BLOCK_BYTES)
            if not data:
                watch.feed(b"", True)
                return _LONG_LINE_AT_END, None
            nl = data.find(b"\n")
            if nl >= 0:
                watch.feed(data[:nl], True)
                return _LONG_LINE, data[nl + 1:]
            watch.feed(data, False)
            skipped += len(data)


_EMPTY_BLOCK = np.zeros(0, dtype=np.uint8)
# the same words whether the line was skipped unread or came whole in a block (the result must not depend on
# the block size)
_LONG_LINE = f"a line of over {MAX_LINE_BYTES} bytes (a lost line end?)"
_LONG_LINE_AT_END = f"a line of over {MAX_LINE_BYTES} bytes without a line end"


def iter_csv(path: Path) -> tuple[LogFormat, ReadNotes, Iterator[Chunk]]:
    """The format of a CSV log and an iterator over its chunks (the file stays open until it is consumed)."""
    try:
        f = open(path, "rb")
    except OSError as exc:
        raise IngestError(path, f"cannot open: {exc.strerror or exc}")
    try:
        fmt = _read_header(path, f)
        f.seek(fmt.data_offset)
    except BaseException:
        f.close()
        raise
    notes = ReadNotes()
    builder = _ChunkBuilder(fmt, notes)
    builder.peek = lambda offset, size: os.pread(f.fileno(), size, offset)

    def chunks() -> Iterator[Chunk]:
        with f:
            blocks = _LineBlocks(f, os.fstat(f.fileno()).st_size - fmt.data_offset)
            blocks.long_line = lambda: _CrRowsOfALongLine(fmt, builder.line)
            for block, cut_last, long_line in blocks:
                if long_line:  # its rows between CRs alone were counted as it was skipped
                    yield Chunk(np.zeros(0, np.int64), np.zeros((0, 4)), np.zeros((0, 4), np.uint8), {},
                                [(builder.line, long_line)])
                    builder.line += 1
                builder.block_offset = blocks.offset
                yield from builder.chunks(block, cut_last)

    return fmt, notes, chunks()


def iter_parquet(path: Path) -> tuple[LogFormat, ReadNotes, Iterator[Chunk]]:
    import pyarrow as pa
    import pyarrow.parquet as pq

    # what pyarrow raises on a damaged file: its own errors, OSError, and ValueError (a column name that is not
    # UTF-8 comes out as UnicodeDecodeError)
    damaged = (pa.ArrowException, OSError, ValueError)
    try:
        pf = pq.ParquetFile(path)
        names = pf.schema_arrow.names
    except damaged as exc:
        raise IngestError(path, f"not a readable Parquet file: {type(exc).__name__}: {exc}")
    fmt = format_from_header(path, list(names), [])
    if pf.metadata.num_rows == 0:
        raise IngestError(path, "no data rows")

    def chunks() -> Iterator[Chunk]:
        line = 1
        try:
            for batch in pf.iter_batches(batch_size=PARQUET_BATCH_ROWS, columns=list(fmt.columns)):
                n = batch.num_rows
                values = np.full((n, 4), np.nan)
                state = np.zeros((n, 4), dtype=np.uint8)
                text: dict[tuple[int, int], str] = {}
                for c, name in enumerate(fmt.columns):
                    col = batch.column(name)
                    if pa.types.is_integer(col.type) or pa.types.is_floating(col.type):
                        # unsafe: an int64 beyond 2^53 becomes its nearest float, which the row checks
                        # quarantine alone (tick_out_of_range), as they would the same number in a CSV
                        v = col.cast(pa.float64(), safe=False).fill_null(np.nan).to_numpy(zero_copy_only=False)
                        values[:, c] = v
                        state[np.isnan(v), c] = MISSING
                    else:
                        tokens = [("" if t is None else str(t)) for t in col.to_pylist()]
                        v, s = parse_tokens(tokens)
                        values[:, c], state[:, c] = v, s
                        for r in np.flatnonzero(s == NON_NUMERIC).tolist():
                            text[(r, c)] = tokens[r]
                yield Chunk(np.arange(line, line + n, dtype=np.int64), values, state, text, [])
                line += n
        except damaged as exc:
            raise IngestError(path, f"Parquet file unreadable after row {line - 1}: {type(exc).__name__}: {exc}",
                              line=line)

    return fmt, ReadNotes(), chunks()


def log_kind(path: Path) -> str | None:
    """"csv" or "parquet" by the file's suffix, in any case (a logger's FAT card writes ``RUN01.CSV``), else None."""
    suffix = Path(path).suffix.lower()
    return suffix[1:] if suffix in (".csv", ".parquet") else None


def open_log(path: Path) -> tuple[LogFormat, ReadNotes, Iterator[Chunk]]:
    """Open ``path`` by its suffix (``.csv`` or ``.parquet``): its format, repair notes and chunks."""
    path = Path(path)
    kind = log_kind(path)
    if kind == "csv":
        return iter_csv(path)
    if kind == "parquet":
        return iter_parquet(path)
    raise IngestError(path, f"unsupported file type '{path.suffix}' (expected .csv or .parquet)")
