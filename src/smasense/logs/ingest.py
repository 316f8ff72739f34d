"""The ``ingest`` stage: every raw log under ``data/raw/<wire>/`` to validated physical units.

Per run: ``data/interim/<wire>/<run_id>.parquet`` (``sample, t_s, v_V, i_mA, d_mm, segment``; the run card
and the row accounting in the file metadata), quarantined rows with their reason in
``data/interim/quarantine/<wire>/<run_id>.csv``, and the counts in ``reports/ingest.json``.
For every file: rows in = rows kept + rows quarantined.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import json
import logging
import os
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
from omegaconf import DictConfig
from tqdm.auto import tqdm

from smasense.config import stage_params
from smasense.errors import ConfigError
from smasense.paths import conf_dir
from smasense.logs.errors import IngestError, shown_path
from smasense.logs.reader import log_kind, open_log
from smasense.logs.runcard import card_path_for, load_run_card, run_id_of, usable_file_name
from smasense.logs.schema import PHYSICAL_COLUMNS
from smasense.logs.validate import REASONS, Validated, Validator, concat_kept
from smasense.util.io import PendingFile, atomic_write_bytes

log = logging.getLogger(__name__)

INTERIM_COLUMNS = ("sample", "t_s", "v_V", "i_mA", "d_mm", "segment")
METADATA_CARD = b"smasense.run_card"
METADATA_INGEST = b"smasense.ingest"


@dataclass
class IngestSettings:
    sample_rate_Hz: float
    physical_range: dict
    on_file_error: str  # "fail" or "skip"
    known_wires: set[str]

    @classmethod
    def from_config(cls, cfg: DictConfig, known_wires: set[str]) -> "IngestSettings":
        c = cfg.ingest
        if c.on_file_error not in ("fail", "skip"):
            raise ConfigError(f"ingest.on_file_error must be 'fail' or 'skip', got {c.on_file_error!r}")
        physical_range = {k: tuple(float(x) for x in c.physical_range[k]) for k in PHYSICAL_COLUMNS[1:]}
        return cls(float(c.sample_rate_Hz), physical_range, str(c.on_file_error), known_wires)


def data_files(wire_dir: Path) -> list[Path]:
    """The logs of one wire folder (``.csv`` and ``.parquet``, in any case; run cards and hidden files excluded)."""
    return sorted(p for p in _visible_files(wire_dir) if log_kind(p))


NOT_A_LOG = "not a log (.csv, .parquet) nor the run card of one"
IN_A_SUBFOLDER = "in a subfolder of the wire folder: only the wire folder's own files are read (move it up a level)"


def ignored_files(wire_dir: Path) -> list[tuple[Path, str]]:
    """What a wire folder holds besides its logs and their run cards (hidden files aside), each with why it is
    not read: a log under another name (``run.txt``, ``run.csv.bak``), a card without its log, or any file in a
    subfolder (a logger writing one folder a day) is reported, never passed over in silence."""
    logs = data_files(wire_dir)
    cards = {card_path_for(p) for p in logs}
    own = [(p, NOT_A_LOG) for p in _visible_files(wire_dir) if p not in cards and not log_kind(p)]
    nested = [(p, IN_A_SUBFOLDER) for p in _files_in_subfolders(wire_dir)]
    return sorted(own + nested)


def _files_in_subfolders(wire_dir: Path) -> list[Path]:
    """The visible files of the wire folder's visible subfolders, at any depth (a hidden folder is skipped)."""
    found = []
    for sub in sorted(p for p in wire_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        for folder, dirs, names in os.walk(sub):
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
            found.extend(Path(folder) / n for n in sorted(names) if not n.startswith("."))
    return found


def _visible_files(wire_dir: Path) -> list[Path]:
    if not wire_dir.is_dir():
        raise IngestError(wire_dir, "no such wire folder (ingest.wires names it): put its logs in data/raw/<wire>/")
    return sorted(p for p in wire_dir.iterdir() if not p.name.startswith(".") and (p.is_file() or p.is_symlink()))


def interim_table(v: Validated | dict, sample_rate_Hz: float) -> pa.Table:
    get = (lambda k: v[k]) if isinstance(v, dict) else (lambda k: getattr(v, k))
    return pa.table({"sample": get("sample"), "t_s": get("sample") / sample_rate_Hz, "v_V": get("v_V"),
                     "i_mA": get("i_mA"), "d_mm": get("d_mm"), "segment": get("segment")})


def parquet_bytes(table: pa.Table, metadata: dict[bytes, bytes]) -> bytes:
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink, compression="zstd")
    return sink.getvalue().to_pybytes()


def _quarantine_lines(records) -> str:
    out = io.StringIO()
    for line, reason, field, value in records:
        value = str(value).replace('"', '""')
        out.write(f'{line},{reason},{field},"{value}"\n')
    return out.getvalue()


_QUARANTINE_HEADER = "line,reason,field,value\n"


def quarantine_csv_bytes(records: list[tuple[int, str, str, str]]) -> bytes:
    return (_QUARANTINE_HEADER + _quarantine_lines(records)).encode()


def read_interim(path: Path) -> tuple[pa.Table, dict]:
    """An interim run and its run card (from the Parquet metadata)."""
    table = pq.read_table(path)
    return table, json.loads(table.schema.metadata[METADATA_CARD])


class _MemorySink:
    """Collects a log's kept rows and quarantine records in memory (tests, benchmarks, small logs).

    Each chunk's rows are copied into arrays sized once for the whole file (grown by doubling if the guess was
    short), so the chunk's own arrays are freed at once and their memory serves the next chunk: the only new
    memory is the result's, and there is no final concatenation. The first chunk's rows are kept as they are
    until a second chunk brings rows: a log of one chunk (up to ``reader.BLOCK_BYTES``) is not copied at all."""

    BYTES_PER_ROW_GUESS = 16  # below a typical CSV row (~25 bytes): one allocation; pages never used are never touched

    def __init__(self, file_bytes: int):
        self.capacity = file_bytes // self.BYTES_PER_ROW_GUESS + 1024
        self.columns: dict[str, np.ndarray] = {}
        self.first: dict | None = None  # the first rows, not copied yet
        self.rows = 0
        self.records: list = []

    def write(self, kept: dict, records: list) -> None:
        self.records.extend(records)
        n = len(kept["sample"])
        if not n:
            return
        if self.first is None and not self.columns:
            self.first = kept
            return
        if self.first is not None:
            first, self.first = self.first, None
            self.columns = {k: np.empty(max(self.capacity, len(a) + n), dtype=a.dtype) for k, a in first.items()}
            self._append(first)
        self._append(kept)

    def _append(self, kept: dict) -> None:
        n = len(kept["sample"])
        if self.rows + n > len(self.columns["sample"]):
            size = max(2 * len(self.columns["sample"]), self.rows + n)
            self.columns = {k: _grown(a[:self.rows], size) for k, a in self.columns.items()}
        for k, a in self.columns.items():
            a[self.rows:self.rows + n] = kept[k]
        self.rows += n

    def kept(self) -> dict:
        if self.first is not None:
            return self.first
        return {k: a[:self.rows] for k, a in self.columns.items()} if self.columns else concat_kept([])


def _grown(a: np.ndarray, size: int) -> np.ndarray:
    out = np.empty(size, dtype=a.dtype)
    out[:len(a)] = a
    return out


class _FileSink:
    """Streams a log's kept rows to its interim Parquet (a row group per chunk) and its quarantine CSV, both
    through temporary files renamed into place at ``close``: memory stays bounded, no partial file appears."""

    def __init__(self, interim_path: Path, quarantine_path: Path, card: dict, sample_rate_Hz: float):
        self.rate = sample_rate_Hz
        self.interim, self.quarantine_file = PendingFile(interim_path), PendingFile(quarantine_path)
        schema = interim_table(concat_kept([]), sample_rate_Hz).schema.with_metadata(
            {METADATA_CARD: json.dumps(card, sort_keys=True).encode()})
        # no dictionary encoding: on these float columns it costs about a quarter of the write time for files
        # about 6 % smaller (1.8 M ADC rows: 0.32 s against 0.43 s, 20.5 MB against 19.4 MB)
        self.writer = pq.ParquetWriter(self.interim.tmp, schema, compression="zstd", use_dictionary=False)
        self.schema = schema
        self.quarantine = open(self.quarantine_file.tmp, "w", encoding="utf-8")  # whatever the locale
        self.quarantine.write(_QUARANTINE_HEADER)
        self.n_records = 0

    def write(self, kept: dict, records: list) -> None:
        if len(kept["sample"]):
            self.writer.write_table(interim_table(kept, self.rate).cast(self.schema))
        if records:
            self.quarantine.write(_quarantine_lines(records))
            self.n_records += len(records)

    def close(self, ingest_meta: dict) -> None:
        self.writer.add_key_value_metadata({METADATA_INGEST: json.dumps(ingest_meta, sort_keys=True).encode()})
        self.writer.close()
        self.quarantine.close()
        self.interim.commit()
        if self.n_records:
            self.quarantine_file.commit()
        else:  # a clean log has no quarantine file (nor the one of an earlier, damaged version)
            self.quarantine_file.discard()
            self.quarantine_file.path.unlink(missing_ok=True)

    def abort(self) -> None:
        for closer in (self.writer.close, self.quarantine.close):
            try:
                closer()
            except Exception:  # already broken: the files go anyway
                pass
        self.interim.discard()
        self.quarantine_file.discard()


class _CommonReasons:
    """A reason that quarantines a large share of a file's rows (at least COMMON_SHARE) in one column (ISO
    date-times in ``t_s``, a signed ADC's negative counts, a channel in other units, a habit that starts after the
    rows it is judged on, a clock restarted without a header): said once for the file with what to check, not only
    row by row in the quarantine."""

    COMMON_SHARE = 0.25  # a quarter: a habit or restart halfway through a log loses half of it

    HINTS = {
        "non_numeric": "the column must hold numbers",
        "missing_value": "a channel not connected or not logged?",
        "adc_out_of_range": "counts must lie in 0..2^bits - 1: check the run card's adc.bits (a signed, bipolar "
                            "ADC's counts are not read)",
        "adc_saturated": "the channel sits at full scale (or the laser at 0): check its range and wiring",
        "out_of_physical_range": "check the column's unit (V, mA, mm) and ingest.physical_range",
        "non_integer": "ADC counts and ticks must be integers: physical units need the header t_s,v_V,i_mA,laser_mm",
        "malformed_row": "rows unlike the recording's first ones: a habit (fixed-width columns, spaces or tabs "
                         "around numbers, a trailing delimiter) that starts after the first 1000 rows it is judged "
                         "on, or one the rows keep only now and then? (README: raw-log format)",
        "off_sampling_grid": "a DAQ restarted without a header, at another offset from the 1 kHz grid? write a "
                             "header at each restart (README: raw-log format)",
        "duplicate_tick": "a logger restarted without a header? write a header at each restart (README: raw-log "
                          "format)",
    }

    def __init__(self):
        self.count: Counter[tuple[str, str]] = Counter()
        self.first: dict[tuple[str, str], tuple[int, str]] = {}

    def add(self, records: list) -> None:
        for line, reason, fld, value in records:
            if reason in self.HINTS:
                self.count[(reason, fld)] += 1
                self.first.setdefault((reason, fld), (line, value))

    def warnings(self, rows_in: int) -> list[str]:
        out = []
        for (reason, fld), n in self.count.items():
            if n >= self.COMMON_SHARE * rows_in:
                line, value = self.first[(reason, fld)]
                hint = self.HINTS[reason]
                if reason == "non_numeric":
                    out.append(f"{fld}: not a number on {n} of {rows_in} rows (first line {line}: {value!r}): "
                               + ("a date-time? t_s must be seconds, a number (e.g. 0.001)" if _DATE_TIME.search(value)
                                  else hint))
                else:
                    out.append(f"{fld or 'rows'}: {reason} on {n} of {rows_in} rows (first line {line}: {value!r}): "
                               f"{hint}")
        return out


_DATE_TIME = re.compile(r"\d{4}-\d\d-\d\d|\d:\d\d")


def _stream_log(path: Path, wire: str, settings: IngestSettings, card: dict, sink) -> dict:
    """Read, check and convert one log into ``sink``; returns its report entry."""
    fmt, notes, chunks = open_log(path)
    validator = Validator(fmt, card, settings.sample_rate_Hz, settings.physical_range)
    reasons: Counter[str] = Counter()  # counts only: bounded memory however many rows are quarantined
    common = _CommonReasons()
    kept = 0
    for chunk in itertools.chain(chunks, [None]):  # None: the end (streamed: one chunk in memory at a time)
        rows, records = validator.feed(chunk) if chunk is not None else validator.finish()
        sink.write(rows, records)
        kept += len(rows["sample"])
        reasons.update(r[1] for r in records)
        common.add(records)
    if validator.rows_in == 0:
        raise IngestError(path, "header only: no data rows", line=1)
    warnings = [*fmt.repairs, *notes.warnings(), *validator.warnings, *common.warnings(validator.rows_in)]
    if fmt.extra_columns:
        warnings.append(f"ignored unknown column(s): {', '.join(c or '(unnamed)' for c in fmt.extra_columns)}")
    if "n_samples" in card and card["n_samples"] != validator.rows_in:
        warnings.append(f"run card n_samples = {card['n_samples']}, file has {validator.rows_in} data rows")
    gaps = validator.gaps
    if gaps["count"]:
        warnings.append(f"{gaps['count']} gap(s), {gaps['missing_ticks']} missing ticks: "
                        f"split into {gaps['count'] + 1} segments")
    entry = {
        "file": shown_path(path), "wire": wire, "run_id": run_id_of(card, path), "split": card["split"],
        "variant": fmt.variant, "rows_in": validator.rows_in, "rows_kept": kept, "rows_quarantined": sum(reasons.values()),
        "reasons": {k: reasons[k] for k in REASONS if reasons[k]}, "gaps": dict(gaps), "warnings": warnings,
    }
    if validator.clock_fit() is not None:
        entry["clock"] = validator.clock_fit()
    if entry["rows_in"] != entry["rows_kept"] + entry["rows_quarantined"]:  # the accounting invariant
        raise IngestError(path, f"internal accounting error: {entry['rows_in']} rows in, {entry['rows_kept']} "
                          f"kept, {entry['rows_quarantined']} quarantined (please report this file)")
    return entry


def ingest_file(path: Path, wire: str, settings: IngestSettings) -> tuple[Validated, dict, dict]:
    """Read, check and convert one log in memory; returns the validated rows, its run card and its report entry."""
    card = load_run_card(path, wire, settings.known_wires, settings.sample_rate_Hz)
    try:
        size_bytes = Path(path).stat().st_size
    except OSError:  # missing or unreadable (a broken link): opening it below says so as the project's error
        size_bytes = 0
    sink = _MemorySink(size_bytes)
    entry = _stream_log(Path(path), wire, settings, card, sink)
    kept = sink.kept()
    result = Validated(kept["sample"].astype(np.int64, copy=False), kept["v_V"], kept["i_mA"], kept["d_mm"],
                       kept["segment"].astype(np.int32, copy=False), sink.records, entry["rows_in"], entry["gaps"],
                       entry["warnings"], kept["line"].astype(np.int64, copy=False))
    return result, card, entry


def ingest_to_files(path: Path, wire: str, settings: IngestSettings, interim_root: Path,
                    runs_of_wire: dict[str, Path] | None = None) -> dict:
    """Ingest one log streaming (bounded memory): its interim Parquet and quarantine CSV; returns its entry.

    ``runs_of_wire``: the run ids of this wire already ingested, and their logs; a log whose run id is among
    them is rejected (its output would replace theirs: a run card copied without a new run_id, or a run saved as
    both .csv and .parquet). The run id is added to it once the log is ingested."""
    card = load_run_card(path, wire, settings.known_wires, settings.sample_rate_Hz)
    run_id = run_id_of(card, path)
    if runs_of_wire is not None and run_id in runs_of_wire:
        raise IngestError(card_path_for(path), f"run_id '{run_id}' is already the run of "
                          f"{runs_of_wire[run_id].name} in data/raw/{wire}/: each log needs its own run_id (its "
                          f"output, data/interim/{wire}/{run_id}.parquet, would replace that run's)", field="run_id")
    sink = _FileSink(interim_root / wire / f"{run_id}.parquet", interim_root / "quarantine" / wire / f"{run_id}.csv",
                     card, settings.sample_rate_Hz)
    try:
        entry = _stream_log(Path(path), wire, settings, card, sink)
        sink.close({k: entry[k] for k in ("rows_in", "rows_kept", "rows_quarantined", "reasons", "gaps")})
    except BaseException:
        sink.abort()
        raise
    if runs_of_wire is not None:
        runs_of_wire[run_id] = path
    return entry


def _count_data_lines(path: Path) -> int:
    try:
        if log_kind(path) == "parquet":
            return pq.ParquetFile(path).metadata.num_rows
        with open(path, "rb") as f:  # in blocks: a file without line ends is not read into memory whole
            return max(0, sum(block.count(b"\n") for block in iter(lambda: f.read(1 << 20), b"")) - 1)
    except Exception:  # unreadable: nothing countable
        return 0


def run_stage(cfg: DictConfig) -> dict:
    """Ingest every log; fail listing every unusable file (or skip them with ``ingest.on_file_error=skip``)."""
    from smasense.tracking.mlflow_utils import stage_run

    raw_root, interim_root = Path(cfg.paths.raw), Path(cfg.paths.interim)
    known = {p.stem for p in (conf_dir() / "wire").glob("*.yaml")}
    settings = IngestSettings.from_config(cfg, known)
    if not raw_root.is_dir():
        raise IngestError(raw_root, "no raw-log folder: run the simulate stage or put logs in data/raw/<wire>/")
    wires = list(cfg.ingest.wires) if cfg.ingest.wires else sorted(p.name for p in raw_root.iterdir() if p.is_dir())
    files = [(w, p) for w in wires for p in data_files(raw_root / w)] if wires else []
    if not files:
        raise IngestError(raw_root, "no raw logs (*.csv, *.parquet) in any data/raw/<wire>/ folder")
    report: dict = {"files": [], "rejected_files": [], "ignored_files": []}
    for wire in wires:
        for other, why in ignored_files(raw_root / wire):
            log.warning("%s: %s: ignored", shown_path(other), why)
            report["ignored_files"].append({"file": shown_path(other), "reason": why})
    errors: list[IngestError] = []
    written: dict[str, set[str]] = {}
    runs: dict[str, dict[str, Path]] = {}  # wire -> run id -> its log
    for wire, path in tqdm(files, desc="ingest", unit="file"):
        try:
            entry = ingest_to_files(path, wire, settings, interim_root, runs.setdefault(wire, {}))
        except IngestError as exc:
            errors.append(exc)
            rows = _count_data_lines(path)
            report["rejected_files"].append({"file": shown_path(path), "wire": wire, "error": str(exc), "rows_in": rows,
                                             "rows_kept": 0, "rows_quarantined": rows})
            if settings.on_file_error == "skip":
                # named by the log's stem, or by its whole name where a run of that id was ingested (its records)
                name = path.name if path.stem in runs[wire] else path.stem
                if not usable_file_name(name):  # not UTF-8, or too long: the error says which
                    name = f"rejected-{hashlib.sha1(os.fsencode(path)).hexdigest()[:12]}"
                atomic_write_bytes(interim_root / "quarantine" / wire / f"{name}.csv",
                                   quarantine_csv_bytes([(0, "file_rejected", exc.field or "", exc.reason)]))
            continue
        for warning in entry["warnings"]:
            log.warning("%s: %s", shown_path(path), warning)
        written.setdefault(wire, set()).add(f"{entry['run_id']}.parquet")
        report["files"].append(entry)
    if errors and settings.on_file_error == "fail":
        raise IngestError(raw_root, f"{len(errors)} unusable file(s) (ingest.on_file_error=skip quarantines them "
                          "and goes on):\n  " + "\n  ".join(str(e) for e in errors))
    for wire in wires:  # outputs of logs that are gone (or now rejected) would be read by later stages
        for stale in (interim_root / wire).glob("*.parquet"):
            if stale.name not in written.get(wire, set()):
                log.warning("removing %s: its raw log is gone or was rejected", stale)
                stale.unlink()
    entries = report["files"] + report["rejected_files"]
    report["totals"] = {k: sum(e[k] for e in entries) for k in ("rows_in", "rows_kept", "rows_quarantined")}
    report["totals"]["files"] = len(report["files"])
    report["totals"]["files_rejected"] = len(report["rejected_files"])
    report["totals"]["files_ignored"] = len(report["ignored_files"])
    reasons: dict[str, int] = {}
    for e in report["files"]:
        for k, n in e["reasons"].items():
            reasons[k] = reasons.get(k, 0) + n
    report["totals"]["reasons"] = reasons
    atomic_write_bytes(Path(cfg.paths.reports) / "ingest.json", json.dumps(report, indent=2).encode())
    with stage_run(cfg.tracking, run_name="ingest", params=stage_params(cfg),
                   tags={"stage": "ingest", "wire": ",".join(sorted(written))}) as mlf:
        if mlf:
            mlf.log_metrics({f"total.{k}": float(v) for k, v in report["totals"].items() if not isinstance(v, dict)})
            mlf.log_metrics({f"quarantined.{k}": float(v) for k, v in reasons.items()})
            for e in report["files"]:
                mlf.log_metrics({f"{e['run_id']}.rows_kept": e["rows_kept"],
                                 f"{e['run_id']}.rows_quarantined": e["rows_quarantined"],
                                 f"{e['run_id']}.warnings": len(e["warnings"])})
                if "clock" in e:
                    mlf.log_metrics({f"{e['run_id']}.clock_offset_ms": e["clock"]["offset_ms"],
                                     f"{e['run_id']}.clock_rate_error_ppm": e["clock"]["rate_error_ppm"]})
            warnings = [f"{e['file']}: {w}" for e in report["files"] for w in e["warnings"]]
            mlf.log_metric("total.warnings", len(warnings))
            mlf.log_text("\n".join(warnings) + "\n" if warnings else "(none)\n", "ingest_warnings.txt")
            mlf.log_dict(report, "ingest.json")
    t = report["totals"]
    log.info("ingested %d file(s): %d rows in, %d kept, %d quarantined, %d file(s) rejected", t["files"],
             t["rows_in"], t["rows_kept"], t["rows_quarantined"], t["files_rejected"])
    return report
