"""Read one raw log (CSV or Parquet, ADC or physical variant) into numeric columns with line numbers.

Nothing is dropped here: rows that cannot be split into fields, empty and non-numeric fields are kept
as masks with their file line numbers, so that validation can quarantine them with a reason.
A clean file takes the fast path (Arrow's C++ reader with fixed column types); a file with any
problem is re-read as text to find each bad field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from smasense.logs.errors import IngestError
from smasense.logs.schema import ADC_COLUMNS, PHYSICAL_COLUMNS

_MISSING_TEXT = {"", "nan", "NaN", "NAN", "NA", "N/A", "null", "NULL", "None"}


@dataclass
class RawTable:
    path: Path
    variant: str                        # "adc" or "physical"
    values: dict[str, np.ndarray]       # float64 per expected column, NaN where unusable
    missing: dict[str, np.ndarray]      # bool: empty / NaN field
    non_numeric: dict[str, np.ndarray]  # bool: text that is not a number
    text: dict[str, np.ndarray] | None  # the fields as text (robust path only), for the quarantine file
    lines: np.ndarray                   # file line of each row (CSV: header is line 1; Parquet: row + 1)
    malformed: list[tuple[int, str]] = field(default_factory=list)  # (line, description) of unsplittable rows
    extra_columns: list[str] = field(default_factory=list)

    @property
    def columns(self) -> tuple[str, ...]:
        return ADC_COLUMNS if self.variant == "adc" else PHYSICAL_COLUMNS

    @property
    def rows_in(self) -> int:
        return len(self.lines) + len(self.malformed)


def _variant(header: list[str], path: Path) -> tuple[str, list[str]]:
    names = set(header)
    for variant, cols in (("adc", ADC_COLUMNS), ("physical", PHYSICAL_COLUMNS)):
        if set(cols) <= names:
            return variant, [c for c in header if c not in cols]
    # name what is missing from the variant the header resembles most
    best = max((ADC_COLUMNS, PHYSICAL_COLUMNS), key=lambda cols: len(set(cols) & names))
    missing = [c for c in best if c not in names]
    raise IngestError(path, f"missing column(s) {', '.join(missing)}: the header must hold "
                      f"{','.join(ADC_COLUMNS)} (ADC counts) or {','.join(PHYSICAL_COLUMNS)} (physical units); "
                      f"found {','.join(header) or 'nothing'}", line=1, field=missing[0])


def _from_text(path: Path, variant: str, text_cols: dict[str, np.ndarray], lines: np.ndarray,
               malformed: list, extra: list[str]) -> RawTable:
    values, missing, non_numeric = {}, {}, {}
    for name, raw in text_cols.items():
        stripped = np.char.strip(raw.astype(str))
        is_missing = np.isin(stripped, list(_MISSING_TEXT))
        parsed = np.full(len(stripped), np.nan)
        ok = ~is_missing
        try:
            parsed[ok] = stripped[ok].astype(np.float64)
            bad = np.zeros(len(stripped), dtype=bool)
        except ValueError:  # some field is not a number: parse one by one to find which
            bad = np.zeros(len(stripped), dtype=bool)
            for k in np.flatnonzero(ok):
                try:
                    parsed[k] = float(stripped[k])
                except ValueError:
                    bad[k] = True
        values[name], missing[name], non_numeric[name] = parsed, is_missing, bad
    return RawTable(path, variant, values, missing, non_numeric, text_cols, lines, malformed, extra)


def read_csv(path: Path) -> RawTable:
    if path.stat().st_size == 0:
        raise IngestError(path, "empty file (0 bytes)")
    with open(path, "rb") as f:
        first = f.readline().decode("utf-8", errors="replace").strip()
    header = [h.strip() for h in first.split(",")]
    variant, extra = _variant(header, path)
    cols = ADC_COLUMNS if variant == "adc" else PHYSICAL_COLUMNS
    read_opts = pacsv.ReadOptions(use_threads=False, block_size=1 << 24)
    try:  # fast path: every field parses as the expected type
        types = {c: (pa.int64() if variant == "adc" else pa.float64()) for c in cols}
        table = pacsv.read_csv(path, read_options=read_opts,
                               parse_options=pacsv.ParseOptions(ignore_empty_lines=False),
                               convert_options=pacsv.ConvertOptions(column_types=types, include_columns=list(cols)))
        values, missing = {}, {}
        for c in cols:
            arr = table.column(c)
            missing[c] = arr.is_null().to_numpy(zero_copy_only=False)
            values[c] = arr.cast(pa.float64()).fill_null(np.nan).to_numpy()
        if variant == "physical":
            for c in cols:
                missing[c] = missing[c] | np.isnan(values[c])
        n = table.num_rows
        if n == 0:
            raise IngestError(path, "header only: no data rows", line=1)
        no_text = {c: np.zeros(n, dtype=bool) for c in cols}
        return RawTable(path, variant, values, missing, no_text, None, np.arange(2, n + 2), [], extra)
    except pa.ArrowInvalid:
        pass
    malformed: list[tuple[int, str]] = []

    def on_invalid(row):
        malformed.append((row.number, f"{row.actual_columns} fields where the header has {row.expected_columns}: "
                                      f"{row.text[:80]!r}"))
        return "skip"

    table = pacsv.read_csv(path, read_options=read_opts,
                           parse_options=pacsv.ParseOptions(ignore_empty_lines=False, invalid_row_handler=on_invalid),
                           convert_options=pacsv.ConvertOptions(column_types={c: pa.string() for c in header},
                                                                include_columns=list(cols),
                                                                strings_can_be_null=False))
    if table.num_rows == 0 and not malformed:
        raise IngestError(path, "header only: no data rows", line=1)
    bad_lines = np.array(sorted(m[0] for m in malformed), dtype=np.int64)
    all_lines = np.arange(2, table.num_rows + len(malformed) + 2)
    lines = np.setdiff1d(all_lines, bad_lines, assume_unique=True)
    text = {c: table.column(c).to_numpy(zero_copy_only=False) for c in cols}
    return _from_text(path, variant, text, lines, sorted(malformed), extra)


def read_parquet(path: Path) -> RawTable:
    try:
        table = pq.read_table(path)
    except (pa.ArrowInvalid, OSError) as exc:
        raise IngestError(path, f"not a readable Parquet file: {exc}")
    variant, extra = _variant(table.column_names, path)
    cols = ADC_COLUMNS if variant == "adc" else PHYSICAL_COLUMNS
    n = table.num_rows
    if n == 0:
        raise IngestError(path, "no data rows")
    lines = np.arange(1, n + 1)
    if all(pa.types.is_integer(table.schema.field(c).type) or pa.types.is_floating(table.schema.field(c).type)
           for c in cols):
        values = {c: table.column(c).cast(pa.float64()).fill_null(np.nan).to_numpy() for c in cols}
        missing = {c: np.isnan(values[c]) for c in cols}
        no_text = {c: np.zeros(n, dtype=bool) for c in cols}
        return RawTable(path, variant, values, missing, no_text, None, lines, [], extra)
    text = {c: table.column(c).cast(pa.string()).fill_null("").to_numpy(zero_copy_only=False) for c in cols}
    return _from_text(path, variant, text, lines, [], extra)


def read_raw(path: Path) -> RawTable:
    """Read ``path`` by its suffix (``.csv`` or ``.parquet``)."""
    path = Path(path)
    if path.suffix == ".csv":
        return read_csv(path)
    if path.suffix == ".parquet":
        return read_parquet(path)
    raise IngestError(path, f"unsupported file type '{path.suffix}' (expected .csv or .parquet)")
