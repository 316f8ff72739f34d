"""Run cards (``<run_id>.run.yaml``): loading and checking against the folder and the pipeline."""

from __future__ import annotations

import datetime
import math
from pathlib import Path

import numpy as np

import yaml

from smasense.logs.errors import IngestError
from smasense.logs.schema import CHANNELS, RUN_CARD_SUFFIX, SPLITS

# libyaml's safe loader where PyYAML has it: the pure-Python one costs ~15 ms a card (a tenth of a
# 2-million-row ingest); both build plain types only
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def card_path_for(data_path: Path) -> Path:
    """``x/run.csv`` or ``x/run.parquet`` -> ``x/run.run.yaml``."""
    return data_path.with_name(data_path.name.rsplit(".", 1)[0] + RUN_CARD_SUFFIX)


def _line_of(data: bytes, offset: int) -> int:
    """The 1-based line of byte ``offset`` of ``data``."""
    return data.count(b"\n", 0, offset) + 1


MAX_RUN_ID_BYTES = 200  # a file name may hold 255 bytes: room for ".parquet" and a temporary name's affixes


def usable_file_name(name: str) -> bool:
    """Whether ``name`` can name an output file: UTF-8 text of at most MAX_RUN_ID_BYTES."""
    try:
        return len(name.encode("utf-8")) <= MAX_RUN_ID_BYTES
    except UnicodeEncodeError:
        return False


def run_id_of(card: dict, data_path: Path) -> str:
    """The run's id (the log's file stem where the card gives none), checked: it names the run's output files
    (``data/interim/<wire>/<run_id>.parquet``), so it must be a plain file name."""
    run_id = card.get("run_id", Path(data_path).stem)
    if (not isinstance(run_id, str) or not run_id.strip() or run_id.startswith(".")
            or any(c in run_id for c in "/\\\0")):
        raise IngestError(card_path_for(data_path), f"run card run_id {run_id!r} must be a plain file name (text, "
                          "not starting with '.', without '/', '\\' or NUL; quote a number: run_id: '0042')",
                          field="run_id")
    for text, where in ((Path(data_path).name, data_path), (run_id, card_path_for(data_path))):
        try:
            text.encode("utf-8")
        except UnicodeEncodeError:
            raise IngestError(where, f"{'the file name' if where == data_path else 'run_id'} is not UTF-8 text (it "
                              "names the run's outputs, reports and logs): rename it",
                              field="file name" if where == data_path else "run_id") from None
    if len(run_id.encode("utf-8")) > MAX_RUN_ID_BYTES:
        raise IngestError(card_path_for(data_path), f"run_id of {len(run_id.encode())} bytes: at most "
                          f"{MAX_RUN_ID_BYTES} (it names the run's output files: {run_id[:40]!r}...)", field="run_id")
    return run_id


# A run card is a few hundred bytes of plain fields. Its values go into the interim file's metadata as JSON, so
# they must be what JSON holds; and libyaml's parser recurses on nested flow collections (``[[[...]]]``): tens of
# thousands deep overflow its C stack (a crash, not an error), so size and depth are bounded before parsing.
MAX_CARD_BYTES = 1 << 16
MAX_CARD_DEPTH = 16
MAX_CARD_VALUES = 10000  # YAML aliases (``&a``/``*a``) can make a short card stand for billions of values


def _check_card_size(text: str, path: Path) -> None:
    data = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    if len(data) > MAX_CARD_BYTES:
        raise IngestError(path, f"run card of {len(data)} bytes: at most {MAX_CARD_BYTES} (a card is a few hundred "
                          "bytes of fields; data belong in the log)")
    step = np.zeros(256, dtype=np.int64)
    step[list(b"[{")], step[list(b"]}")] = 1, -1
    depth = np.cumsum(step[data])  # brackets inside quoted text count too: no real card comes near the limit
    if len(depth) and depth.max() > MAX_CARD_DEPTH:
        at = int(np.argmax(depth > MAX_CARD_DEPTH))
        raise IngestError(path, f"run card nests '[' or '{{' over {MAX_CARD_DEPTH} deep", line=_line_of(
            text.encode("utf-8"), at))


def _plain_card(node, path: Path, where: str = "", depth: int = 0, budget: list[int] | None = None):
    """The card's values as JSON holds them: a date or date-time (``date: 2026-12-13``, which YAML reads as a date)
    becomes its ISO text; a key that is not text, or a value that is neither text, number, boolean, null, list
    nor mapping (``!!binary``, ``!!set``), or a card nested too deep or too large, is an error naming the field."""
    budget = [MAX_CARD_VALUES] if budget is None else budget
    budget[0] -= 1
    field = where or "the card"
    if budget[0] < 0 or depth > MAX_CARD_DEPTH:
        raise IngestError(path, f"run card too large or nested too deep at '{field}' (over {MAX_CARD_VALUES} values "
                          f"or {MAX_CARD_DEPTH} levels)", field=where or None)
    if isinstance(node, dict):
        out = {}
        for key, value in node.items():
            if not isinstance(key, str):
                raise IngestError(path, f"run card key {key!r} {f'under {where!r} ' if where else ''}must be text "
                                  "(quote it)", field=where or str(key))
            out[key] = _plain_card(value, path, f"{where}.{key}" if where else key, depth + 1, budget)
        return out
    if isinstance(node, list):
        return [_plain_card(v, path, f"{where}[{k}]", depth + 1, budget) for k, v in enumerate(node)]
    if isinstance(node, (datetime.date, datetime.datetime)):
        return node.isoformat()
    if node is None or isinstance(node, (str, bool, int, float)):
        return node
    raise IngestError(path, f"run card field '{field}' holds a {type(node).__name__} ({str(node)[:40]}): write it as "
                      "text, a number or a list", field=where or None)


def _number(card: dict, path: Path, *keys: str, positive: bool = False) -> float:
    node = card
    for k in keys:
        if not isinstance(node, dict) or k not in node:
            raise IngestError(path, f"run card is missing '{'.'.join(keys)}'", field=".".join(keys))
        node = node[k]
    if isinstance(node, bool) or not isinstance(node, (int, float)) or not math.isfinite(node):
        raise IngestError(path, f"run card field '{'.'.join(keys)}' must be a finite number, got {node!r}",
                          field=".".join(keys))
    if positive and node <= 0:
        raise IngestError(path, f"run card field '{'.'.join(keys)}' must be > 0, got {node}", field=".".join(keys))
    return float(node)


def load_run_card(data_path: Path, folder_wire: str, known_wires: set[str], sample_rate_Hz: float) -> dict:
    """The run card beside ``data_path``, checked: present, complete, consistent with folder and pipeline."""
    path = card_path_for(data_path)
    if not path.exists():
        raise IngestError(data_path, f"missing run card {path.name} (every log needs one: wire, split, "
                          "sampling rate, ADC and calibration; see README 'Raw-log format')")
    try:
        text = path.read_bytes().decode("utf-8")
    except OSError as exc:
        raise IngestError(path, f"cannot read the run card: {exc.strerror or exc}")
    except UnicodeDecodeError as exc:
        line = _line_of(exc.object, exc.start)
        raise IngestError(path, f"run card is not UTF-8 text (byte {exc.object[exc.start]:#04x} at offset "
                          f"{exc.start}): save it as UTF-8", line=line)
    _check_card_size(text, path)
    try:
        card = yaml.load(text, Loader=_YAML_LOADER)
    except yaml.YAMLError as exc:
        line = getattr(getattr(exc, "problem_mark", None), "line", None)
        raise IngestError(path, f"run card is not valid YAML: {exc}", line=None if line is None else line + 1)
    if not isinstance(card, dict):
        raise IngestError(path, "run card must be a mapping of fields")
    card = _plain_card(card, path)
    wire = card.get("wire")
    if not isinstance(wire, str) or wire not in known_wires:
        raise IngestError(path, f"run card wire {wire!r} is not a known wire type "
                          f"({', '.join(sorted(known_wires))}; add conf/wire/<name>.yaml)", field="wire")
    if wire != folder_wire:
        raise IngestError(path, f"run card wire '{wire}' does not match its folder data/raw/{folder_wire}/",
                          field="wire")
    if card.get("split") not in SPLITS:
        raise IngestError(path, f"run card split {card.get('split')!r} must be one of {', '.join(SPLITS)}",
                          field="split")
    run_id_of(card, data_path)
    rate = _number(card, path, "sample_rate_Hz", positive=True)
    if abs(rate - sample_rate_Hz) > 1e-9 * sample_rate_Hz:
        raise IngestError(path, f"run card sample_rate_Hz = {rate:g}, but the pipeline works at "
                          f"{sample_rate_Hz:g} Hz (ingest.sample_rate_Hz)", field="sample_rate_Hz")
    bits = _number(card, path, "adc", "bits", positive=True)
    if bits != int(bits) or not 8 <= bits <= 24:
        raise IngestError(path, f"run card adc.bits must be an integer in 8..24, got {bits}", field="adc.bits")
    # the card's only integer field: an integral float (``bits: 16.0``, what some YAML writers emit) is that
    # integer; stored as int so every reader of the card (calibration's bit shift, the interim file) gets one
    card["adc"]["bits"] = int(bits)
    reference_V = _number(card, path, "adc", "reference_V", positive=True)
    for channel in CHANNELS:
        gain = _number(card, path, "calibration", channel, "gain_per_V")
        offset = _number(card, path, "calibration", channel, "offset")
        # counts convert to gain * [0, reference_V] + offset: finite at full scale, or every value would be inf
        if not math.isfinite(gain * reference_V + offset) or not math.isfinite(gain * reference_V):
            raise IngestError(path, f"run card adc.reference_V = {reference_V:g} with calibration.{channel}."
                              f"gain_per_V = {gain:g} and offset {offset:g} overflows at full scale: not a finite "
                              f"value (check the card's units)", field="adc.reference_V")
    return card
