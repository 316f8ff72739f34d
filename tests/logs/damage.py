"""Damaged logs made from valid ones, and what ingest must do with any of them (shared by
``test_fuzz_ingest.py`` and ``scripts/fuzz_ingest.py``).

The promise checked: ingest ends either with the project's own ``IngestError`` (naming the file) or with
rows where rows in = kept + quarantined, every quarantined row has a line and a known reason, no line is
counted twice, no copy of a row is kept (a line repeated, a block sent again), every kept row is exactly what its
line says (read by an independent parse), ticks only go
up, a segment starts at each gap, and the result does not depend on how the file is cut into blocks.
One local damage (a byte, a line) loses at most the two rows it touches.
"""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import numpy as np
from hypothesis import strategies as st

from smasense.logs import reader
from smasense.logs.calibration import card_to_physical
from smasense.logs.errors import IngestError
from smasense.logs.ingest import ingest_file
from smasense.logs.validate import REASONS

from logfiles import CARD, SETTINGS, write_bytes

ADC_HEADER = ["sample", "v_adc", "i_adc", "laser_adc"]
PHYSICAL_HEADER = ["t_s", "v_V", "i_mA", "laser_mm"]
INTERESTING = [b",", b"\n", b"\r", b"-", b"+", b".", b'"', b"e", b" ", b"#", b"0", b"9", b"\x00", b"\xff", b";",
               b"nan", b"inf", b"\t", b"\xef\xbb\xbf"]


# clock rate errors of the long physical-unit logs (ppm): none, a DAQ crystal's, and one past the 1000 ppm limit
LONG_LOG_PPM = [0.0, 40.0, -150.0, 600.0, -900.0, 1500.0]
MAX_CLOCK_PPM = 1000.0


@st.composite
def valid_logs(draw, long_physical: bool = False):
    """(lines, line end, delimiter, decimal mark, variant, clock): a valid log in one of the habits ingest
    repairs. ``long_physical``: a physical-unit log of over 2000 rows (the clock's rate fit, its refits and the
    rate limit run), from a DAQ clock ``clock["ppm"]`` off (past the limit: the file must be rejected on t_s)."""
    variant = "physical" if long_physical else draw(st.sampled_from(["adc", "physical"]))
    n = draw(st.integers(2001, 4000)) if long_physical else draw(st.integers(1, 60))
    ppm = draw(st.sampled_from(LONG_LOG_PPM)) if long_physical else 0.0
    start = draw(st.integers(0, 10 ** 6))
    rng = np.random.default_rng(draw(st.integers(0, 2 ** 32 - 1)))
    delimiter, decimal = draw(st.sampled_from([(",", "."), (",", "."), (";", ","), ("\t", ".")]))
    space = draw(st.sampled_from(["", "", " "]))
    quote = draw(st.sampled_from(["", "", '"']))
    end = draw(st.sampled_from(["\n", "\n", "\r\n"]))
    if variant == "adc":
        header = ADC_HEADER
        rows = [[str(start + k)] + [str(x) for x in rng.integers(1, 65534, 3)] for k in range(n)]
    else:
        header = PHYSICAL_HEADER
        offset = draw(st.sampled_from([0.0, 0.0, 0.0004, -0.0002]))
        numbers = [((start + k * (1 + ppm * 1e-6)) / 1000 + offset, rng.uniform(0, 29), rng.uniform(0, 299),
                    rng.uniform(-0.9, 10.9)) for k in range(n)]
    order = draw(st.permutations(range(4)))
    if variant == "physical":  # a DAQ's fixed decimals, or pandas' to_csv of float64 (repr: up to 17 digits)
        as_pandas = draw(st.sampled_from([False, False, True]))
        rows = [[repr(float(x)) for x in r] if as_pandas else
                [f"{r[0]:.7f}", f"{r[1]:.4f}", f"{r[2]:.3f}", f"{r[3]:.5f}"] for r in numbers]
        rows = [[f.replace(".", decimal) for f in r] for r in rows]
    lines = [(delimiter + space).join(quote + r[i] + quote for i in order) for r in [header] + rows]
    clock = None if variant == "adc" else {"ppm": ppm, "start": start, "offset_s": offset,
                                            "rejected_as": "t_s" if abs(ppm) > MAX_CLOCK_PPM else None}
    return lines, end, delimiter, decimal, variant, clock


def _byte_op(draw, data: bytes) -> bytes:
    kind = draw(st.sampled_from(["flip", "insert", "delete"]))
    pos = draw(st.integers(0, max(0, len(data) - 1)))
    if kind == "flip":
        return data[:pos] + bytes([draw(st.integers(0, 255))]) + data[pos + 1:]
    if kind == "insert":
        what = draw(st.one_of(st.sampled_from(INTERESTING), st.binary(min_size=1, max_size=4)))
        return data[:pos] + what + data[pos:]
    return data[:pos] + data[pos + draw(st.integers(1, 5)):]


def _line_op(draw, lines: list[bytes]) -> list[bytes]:
    if len(lines) < 3:
        return lines
    kind = draw(st.sampled_from(["cut", "duplicate", "swap", "drop", "resend"]))
    k = draw(st.integers(1, len(lines) - 2))
    lines = list(lines)
    if kind == "resend":  # a logger sending a block of rows again, a few rows after it (or at once)
        block = lines[k:k + draw(st.integers(1, 8))]
        at = min(k + len(block) + draw(st.integers(0, 3)), len(lines) - 1)
        lines[at:at] = block
    elif kind == "cut":
        lines[k] = lines[k][:draw(st.integers(0, max(0, len(lines[k]) - 1)))]
    elif kind == "duplicate":
        lines.insert(k, lines[k])
    elif kind == "swap":
        lines[k], lines[k + 1] = lines[k + 1], lines[k]
    else:
        del lines[k]
    return lines


def _header_op(draw, header: str, delimiter: str) -> str:
    names = header.split(delimiter)
    kind = draw(st.sampled_from(["rename", "case", "drop", "add", "reorder", "empty"]))
    k = draw(st.integers(0, len(names) - 1))
    if kind == "rename":
        names[k] = draw(st.text(max_size=8))
    elif kind == "case":
        names[k] = names[k].upper()
    elif kind == "drop":
        del names[k]
    elif kind == "add":
        names.insert(k, draw(st.sampled_from(["temp_C", "", "sample", "x y"])))
    elif kind == "reorder":
        names = names[::-1]
    else:
        names = [""]
    return delimiter.join(names)


def _encode(draw, data: bytes) -> bytes:
    encoding = draw(st.sampled_from(["utf-16", "utf-16-le", "utf-16-be", "utf-32", "utf-8-sig", "latin-1"]))
    text = data.decode("utf-8", errors="replace")
    if encoding == "latin-1":
        pos = draw(st.integers(0, len(text)))
        return (text[:pos] + "°µ" + text[pos:]).encode("latin-1", errors="replace")
    return text.encode(encoding)


def _row_values(lines: list[str]) -> set[tuple[str, ...]]:
    """A valid log's rows as (tick, v, i, laser) text, whatever its column order."""
    delimiter = next(d for d in ("\t", ";", ",") if d in lines[0])
    names = [n.strip(' "') for n in lines[0].split(delimiter)]
    rows = [[f.strip(' "') for f in line.split(delimiter)] for line in lines[1:]]
    return {tuple(r[names.index(c)] for c in ADC_HEADER) for r in rows} if set(ADC_HEADER) <= set(names) else set()


def _joined_export(draw, variant: str, seen: set) -> bytes:
    """A second ADC export joined on behind the first (``cat a.csv b.csv``), in its own habits (delimiter, column
    order, spaces, quotes, line ends), perhaps behind a byte-order mark or Excel's ``sep=`` line. Physical-unit logs
    are not joined: the second's clock would need its own oracle."""
    if variant != "adc":
        return b""
    lines, end, delimiter, *_ = draw(valid_logs())
    while not set(ADC_HEADER) <= set(lines[0].replace('"', "").replace(" ", "").split(delimiter)):
        lines, end, delimiter, *_ = draw(valid_logs())
    rows = _row_values(lines)
    if rows & seen:  # rows of an export joined before: a file joined with itself is another test
        return b""
    seen |= rows
    prefix = draw(st.sampled_from([b"", b"", b"\xef\xbb\xbf", f"sep={delimiter}\n".encode()]))
    return prefix + "".join(line + end for line in lines).encode()


@st.composite
def damaged_logs(draw, local_only: bool = False, long_physical: bool = False):
    """(bytes, valid log, whether the damage is one local change); ``local_only``: one byte or one line;
    ``long_physical``: made from a long physical-unit log (see ``valid_logs``)."""
    valid = draw(valid_logs(long_physical))
    lines, end, delimiter, decimal, variant, _ = valid
    data = "".join(line + end for line in lines).encode()
    header_len = len(lines[0].encode()) + len(end)
    n_ops = 1 if local_only else draw(st.integers(0, 4))
    seen = _row_values(lines) if variant == "adc" else set()  # the rows of the exports joined so far
    for _ in range(n_ops):
        family = draw(st.sampled_from(["byte", "line"] if local_only else ["byte", "byte", "line", "header",
                                                                            "encoding", "truncate", "join"]))
        if family == "byte":
            if local_only:  # inside the data rows: the header is another test
                body = _byte_op(draw, data[header_len:]) if len(data) > header_len else data[header_len:]
                data = data[:header_len] + body
            else:
                data = _byte_op(draw, data)
        elif family == "line":
            data = b"\n".join(_line_op(draw, data.split(b"\n")))
        elif family == "header":
            head, sep, rest = data.partition(b"\n")
            data = _header_op(draw, head.decode("utf-8", errors="replace"), delimiter).encode() + sep + rest
        elif family == "encoding":
            data = _encode(draw, data)
        elif family == "join":
            data += _joined_export(draw, variant, seen)
        else:
            data = data[:draw(st.integers(0, len(data)))]
    return data, valid, local_only


def _oracle_fields(raw: bytes, header: list[str], delimiter: str, decimal: str) -> list[float]:
    """The four values a line says, read independently of the reader (csv module and ``float``)."""
    text = raw.decode("utf-8")
    text = text[:-1] if text.endswith("\r") else text
    written = next(csv.reader([text], delimiter=delimiter))
    if len(written) == len(header) + 1 and written[-1].strip(" ") == "":
        written = written[:-1]
    assert len(written) == len(header), (raw, header)
    # the valid logs' habit: (delimiter + space).join(...), space "" or " ": none before the first field, the same
    # before each of the others, none after any (a space or tab elsewhere is damage: a digit damaged into it)
    before = [f[:len(f) - len(f.lstrip(" \t"))] for f in written]
    after = [f[len(f.rstrip(" \t")):] for f in written]
    assert before[0] == "" and len(set(before[1:])) <= 1 and set(before[1:]) <= {"", " "} and set(after) == {""}, \
        ("kept a damaged line (spacing)", raw)
    fields = [f.strip(" ").strip('"') for f in written]
    names = ADC_HEADER if set(ADC_HEADER) <= set(header) else PHYSICAL_HEADER
    # the valid logs have no tab in a field nor a '+': one there is damage, not a habit (float() would strip the
    # tab and read the sign, counting a row kept wrong as correct)
    assert not any("\t" in f or f.startswith("+") for f in fields), ("kept a damaged line", raw)
    return [float(fields[header.index(c)].replace(decimal, ".")) for c in names]


def _header_of(data: bytes, delimiter: str) -> list[str]:
    head = data.split(b"\n", 1)[0]
    head = head[3:] if head.startswith(b"\xef\xbb\xbf") else head
    names = [h.strip(" \t").strip('"') for h in next(csv.reader([head.decode("utf-8", errors="replace").rstrip("\r")],
                                                                 delimiter=delimiter, skipinitialspace=True))]
    return names[:-1] if names and names[-1] == "" else names


def _first_header(data: bytes, delimiter: str) -> tuple[list[str], str, int]:
    """The names, delimiter and line of the file's header: line 1, or line 2 behind Excel's ``sep=`` line (which
    names the delimiter: a first export cut to nothing leaves the joined one's)."""
    body = data[3:] if data.startswith(b"\xef\xbb\xbf") else data
    first, _, rest = body.partition(b"\n")
    match = reader._EXCEL_SEPARATOR.fullmatch(first)
    if match:
        return _header_of(rest, match.group(1).decode()), match.group(1).decode(), 2
    return _header_of(data, delimiter), delimiter, 1


def _repeated_header(raw: bytes, fmt: reader.LogFormat) -> reader.LogFormat | None:
    """The format of a repeated header on this line (the header itself parsed by the reader's own line parser: the
    property is about the rows it governs), found where the reader promises to find one: the whole line, behind a
    byte-order mark or NUL bytes, or at the end of a row cut off; else None."""
    kind, content = reader._parse_line(raw, fmt)
    candidates = []
    if kind == "row" and raw.startswith(b"\xef\xbb\xbf"):
        candidates.append(raw[3:])
    elif kind == "row" and raw.startswith(b"\0"):
        candidates.append(raw.lstrip(b"\0"))
    elif kind == "malformed":
        candidates += [raw[at:] for at in reader.header_starts(raw, {*fmt.header, *fmt.columns})]
    elif kind in ("header", "remap"):
        return fmt if kind == "header" else content
    for candidate in candidates:
        kind, content = reader._parse_line(candidate, fmt)
        if kind in ("header", "remap"):
            return fmt if kind == "header" else content
    return None


def _decimal_after(file_lines: list[bytes], k: int, delimiter: str) -> str:
    """README's rule for the decimal mark of the rows after the header on line ``k + 1``: a comma in a ';' or tab file
    whose first 64 KB of rows hold more commas than points."""
    rows = b"\n".join(file_lines[k + 1:])[:65536]
    return "," if delimiter != "," and rows.count(b",") > rows.count(b".") else "."


def _headers_in_effect(file_lines: list[bytes], header: list[str], delimiter: str,
                       header_line: int) -> tuple[list[tuple[list[str], str, str]], list[int]]:
    """The header (names, delimiter, decimal mark) each line is read with: the first, then each repeated header's (a
    second export joined on, in another column order or delimiter); and the recording each line is in (the number of
    repeated headers before it)."""
    first = (header, delimiter, _decimal_after(file_lines, header_line - 1, delimiter))
    try:
        fmt = reader.format_from_header(Path("x.csv"), list(header), [], delimiter)
    except IngestError:  # not a header of the columns: no row is kept, nothing to read
        return [first] * len(file_lines), [0] * len(file_lines)
    out = [first] * header_line
    recording = [0] * header_line
    current = first
    for k in range(header_line, len(file_lines)):
        found = _repeated_header(file_lines[k].rstrip(b"\n"), fmt)
        recording.append(recording[-1] + (found is not None))
        if found is not None:
            fmt = reader.format_from_header(Path("x.csv"), list(found.header), [], found.delimiter)
            # the same delimiter keeps its decimal mark; another one's is found from the rows after it
            decimal = current[2] if fmt.delimiter == current[1] else _decimal_after(file_lines, k, fmt.delimiter)
            current = (fmt.header, fmt.delimiter, decimal)
        out.append(current)
    return out, recording


def ingest_bytes(folder: Path, data: bytes):
    """(result, entry) or the IngestError, for a log with these bytes."""
    path = write_bytes(folder, data)
    try:
        result, _, entry = ingest_file(path, "type1", SETTINGS)
    except IngestError as exc:
        # the project's error names the file and the line, and the field where it names one
        assert exc.path.endswith("run.csv") and str(exc).startswith(f"{exc.path}, line ") and exc.reason, exc
        assert isinstance(exc.line, int) and exc.line >= 1, exc
        assert exc.field is None or exc.field in exc.reason, exc
        return exc
    return result, entry


def check_damaged_log(folder: Path, data: bytes, valid, local_only: bool, block_bytes: int) -> str:
    """Ingest ``data`` and check every promise; returns "rejected" or "rows"."""
    lines, _, delimiter, decimal, _, clock = valid
    rejected_as = clock and clock["rejected_as"]
    out = ingest_bytes(folder, data)
    if isinstance(out, IngestError):
        # one local damage may only empty a log of at most two rows (of one the log must pass)
        assert not (local_only and len(lines) > 3 and not rejected_as), \
            f"one local damage rejected the whole file: {out}"
        return "rejected"
    assert not (local_only and rejected_as), f"a clock {clock['ppm']:+g} ppm off was not rejected"
    result, entry = out
    assert entry["rows_in"] == entry["rows_kept"] + entry["rows_quarantined"]
    q_lines = [r[0] for r in result.quarantine]
    assert all(r[1] in REASONS and isinstance(r[3], str) for r in result.quarantine), result.quarantine
    step, new_segment = np.diff(result.sample), np.diff(result.segment)
    assert np.all(np.isin(new_segment, (0, 1))), "segments are numbered in order"
    # within a segment ticks go up by one; a segment starts at each gap, or at a logger restart (a repeated
    # header), where the counter may start again
    assert np.all(step[new_segment == 0] == 1) and np.all(new_segment[step > 1] == 1), "ticks must only go up"
    file_lines = data.split(b"\n")
    kept_lines = result.lines.tolist()
    assert entry["rows_kept"] == len(result.sample) == len(kept_lines)
    assert all(2 <= line <= len(file_lines) for line in q_lines + kept_lines)
    assert len(set(q_lines) | set(kept_lines)) == entry["rows_in"], "a line counted twice"
    header, delimiter, header_line = _first_header(data, delimiter)
    # the valid log's clock holds for the stamps only where the t_s column is still the valid log's
    valid_header = _header_of(lines[0].encode(), delimiter)
    stamps_moved = "t_s" in header and "t_s" in valid_header and header.index("t_s") != valid_header.index("t_s")
    in_effect, recording = _headers_in_effect(file_lines, header, delimiter, header_line)
    grid_shift = None  # the kept rows' ticks less the ticks their stamps are on: the same for every row
    for k, line in enumerate(kept_lines):  # every kept row is exactly what its line says
        tick, v, i, laser = _oracle_fields(file_lines[line - 1], *in_effect[line - 1])
        if set(ADC_HEADER) <= set(header):
            assert result.sample[k] == tick
            expected = [card_to_physical(CARD, ch, np.array([x]))[0] for ch, x in (("v", v), ("i", i),
                                                                                ("laser", laser))]
        elif stamps_moved:  # a header altered so that t_s names another column: whatever offset was fitted to it
            assert abs(tick * 1000 - result.sample[k]) <= 1.0, (line, file_lines[line - 1], result.sample[k])
            expected = [v, i, laser]
        else:  # the tick the stamp is on, its clock's offset and rate taken out
            start, ppm, offset_ms = (clock["start"], clock["ppm"], clock["offset_s"] * 1000) if clock else (0, 0, 0)
            on_grid = start + (tick * 1000 - offset_ms - start) / (1 + ppm * 1e-6)
            # a log too short for its rate to be fitted is aligned at the nominal rate (README): a stamp damaged far
            # from the others (40.0 -> 0.0) is then on the tick its stamp says, not one the true rate would put it at
            nominal = start + (tick * 1000 - offset_ms - start)
            rate_followed = (entry.get("clock") or {}).get("rate_followed")
            # which grid point is a tick is the fitted offset's choice: one fitted near half a sample (0.4 ms
            # drifting to 0.6 ms over a log too short for its rate to be fitted) may number every row one on
            if grid_shift is None:
                grid_shift = round(result.sample[k] - (on_grid if rate_followed else nominal))
            assert abs(grid_shift) <= 1, (line, file_lines[line - 1], result.sample[k], on_grid)
            assert abs(on_grid + grid_shift - result.sample[k]) <= 0.5 or (
                not rate_followed and abs(nominal + grid_shift - result.sample[k]) <= 0.5), (
                line, file_lines[line - 1], result.sample[k])
            expected = [v, i, laser]
        assert [result.v_V[k], result.i_mA[k], result.d_mm[k]] == expected, (line, file_lines[line - 1])
    # the valid logs' rows are all different: a row kept twice is a copy kept (a line repeated, a block sent again)
    # (a copy is the same tick and values: the same text under another column order is another row)
    kept_text = list(zip(result.sample.tolist(), result.v_V.tolist(), result.i_mA.tolist(), result.d_mm.tolist()))
    joined_twice = any("the same export joined on twice" in w for w in entry["warnings"])  # said, kept
    # values that stay the same over a segment of 2 rows or more are an idle rig's as far as any reader can tell (a
    # restarted logger measures them again: README, "a block sent again"), so a row of them kept twice is no copy shown
    idle = {s for s in set(result.segment.tolist())
            if np.count_nonzero(result.segment == s) >= 2 and len({kept_text[j][1:] for j in
                                                                  np.flatnonzero(result.segment == s)}) == 1}
    # and a row of one recording sent again in a later one, behind a repeated header, is not looked for (README: known
    # limit; only a recording's first rows are compared with the one before it)
    copies = {t for t, n in Counter(kept_text).items() if n > 1}
    for c in copies:
        where = [j for j, t in enumerate(kept_text) if t == c]
        in_recordings = [recording[kept_lines[j] - 1] for j in where]
        assert joined_twice or any(result.segment[j] in idle for j in where) or len(set(in_recordings)) == len(
            where), ("a copy of a row kept", [kept_lines[j] for j in where])
    if local_only:
        assert entry["rows_kept"] >= len(lines) - 1 - 2, (entry, result.quarantine)
    saved = reader.BLOCK_BYTES
    reader.BLOCK_BYTES = block_bytes
    try:
        other = ingest_bytes(folder / "blocks", data)
    finally:
        reader.BLOCK_BYTES = saved
    assert not isinstance(other, IngestError), other
    np.testing.assert_array_equal(other[0].lines, result.lines)
    for column in ("sample", "v_V", "i_mA", "d_mm", "segment"):  # the rows' every output, segments too
        np.testing.assert_array_equal(getattr(other[0], column), getattr(result, column), err_msg=column)
    assert other[0].quarantine == result.quarantine
    return "rows"
