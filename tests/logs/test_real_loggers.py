"""Logs as real data loggers and spreadsheet exports write them: each habit is repaired with a warning or
rejected clearly (README "Raw-log format"), and the cases of issue 14 that used to break ingest."""

from __future__ import annotations

import math

import numpy as np
import pytest

from smasense.logs.errors import IngestError
from smasense.logs import reader

from logfiles import N, adc_lines, ingest, physical_lines, text, write, write_bytes


def clean(tmp_path):
    result, _ = ingest(write(tmp_path / "clean", adc_lines()))
    return result


def same_rows(a, b, segments=True):
    np.testing.assert_array_equal(a.sample, b.sample)
    np.testing.assert_array_equal(a.v_V, b.v_V)
    np.testing.assert_array_equal(a.i_mA, b.i_mA)
    np.testing.assert_array_equal(a.d_mm, b.d_mm)
    if segments:  # a segment counted per block passed every other check
        np.testing.assert_array_equal(a.segment, b.segment)


def warned(entry, words):
    assert any(words in w for w in entry["warnings"]), entry["warnings"]


# ---------------------------------------------------------------- the cases of issue 14

def test_spaces_after_the_delimiters_are_stripped(tmp_path):
    lines = [", ".join(line.split(",")) for line in adc_lines()]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == N
    same_rows(result, clean(tmp_path))
    warned(entry, "spaces before numbers stripped on 50 line(s)")


def test_utf8_byte_order_mark_is_removed(tmp_path):
    result, entry = ingest(write_bytes(tmp_path, b"\xef\xbb\xbf" + text(adc_lines())))
    assert entry["rows_kept"] == N
    same_rows(result, clean(tmp_path))
    warned(entry, "UTF-8 byte-order mark removed")


@pytest.mark.parametrize("lines", [adc_lines, physical_lines])
def test_exports_joined_with_their_byte_order_marks_are_two_recordings(tmp_path, lines):
    # ``cat a.csv b.csv``: the second header behind its mark was a non-numeric row, and the second recording's
    # ticks, from 0 again, were quarantined as out of order up to where the first had stopped
    bom = b"\xef\xbb\xbf"
    result, entry = ingest(write_bytes(tmp_path, bom + text(lines(30)) + bom + text(lines(40))))
    assert entry["rows_kept"] == 70 and entry["rows_quarantined"] == 0, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(30), np.arange(40)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(30), np.ones(40)])
    warned(entry, "UTF-8 byte-order mark inside the file (exports joined?) removed on 1 line(s) (line 32)")
    # a mark before a data row is damage (bytes inserted): that row is quarantined, not repaired
    damaged = text(lines(30)[:8]) + bom + text(lines(30)[8:])
    result, entry = ingest(write_bytes(tmp_path / "damaged", damaged))
    assert entry["rows_kept"] == 29 and entry["reasons"] == {"non_numeric": 1}


def test_a_logger_restarted_after_zero_filled_bytes_keeps_its_new_recording(tmp_path):
    # power lost in a preallocated (zero-filled) file, the logger restarted after it: the NUL bytes joined the new
    # header into a non-numeric row, and the new recording's ticks were quarantined as out of order
    data = text(adc_lines(30)) + b"\x00" * 5000 + text(adc_lines(20))
    result, entry = ingest(write_bytes(tmp_path, data))
    assert entry["rows_kept"] == 50 and entry["reasons"] == {"malformed_row": 1}
    assert result.quarantine[0][:2] == (32, "malformed_row") and "5000 NUL bytes" in result.quarantine[0][3]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(30), np.arange(20)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(30), np.ones(20)])


def test_excel_separator_line_names_the_delimiter(tmp_path):
    # Excel's "sep=;" first line was read as the header: the file was rejected for missing columns
    lines = [line.replace(",", ";") for line in adc_lines()]
    result, entry = ingest(write_bytes(tmp_path, b"sep=;\r\n" + text(lines, "\r\n") + b"sep=;\r\n"
                                       + text(lines, "\r\n")))
    assert entry["rows_kept"] == 2 * N and entry["rows_quarantined"] == 0, entry["reasons"]
    same_rows(result, ingest(write(tmp_path / "clean", adc_lines() + adc_lines()))[0])
    np.testing.assert_array_equal(result.lines[:N], np.arange(3, N + 3))  # the file's own line numbers
    warned(entry, "Excel's 'sep=;' line read as the delimiter")
    warned(entry, f"1 Excel 'sep=' (of exports joined?) line(s) skipped (line {N + 3})")


@pytest.mark.parametrize("force_slow", [False, True])
@pytest.mark.parametrize("token", ["-nan", "+nan", "nan", "NaN", "-NaN", "NA", "null"])
def test_nan_tokens_are_missing_values_on_every_path(tmp_path, token, force_slow):
    lines = physical_lines()
    lines[5] = f"0.004,{token},50.04,0.4"
    if force_slow:  # a row the scanner leaves to the reference path, as any damaged row does
        lines[20] = "0.019,abc,50.19,1.9"
    result, entry = ingest(write(tmp_path, lines))
    assert (6, "missing_value", "v_V") == result.quarantine[0][:3]
    assert not np.isnan(result.v_V).any()
    assert entry["rows_kept"] == N - 1 - force_slow


def test_one_corrupt_tick_is_one_bad_row(tmp_path):
    lines = adc_lines()
    lines[21] = "2000000,10020,20020,13020"
    result, entry = ingest(write(tmp_path, lines))
    assert result.quarantine == [(22, "tick_jump", "sample", "2000000")]
    assert entry["rows_kept"] == N - 1 and entry["gaps"]["count"] == 1 and entry["gaps"]["missing_ticks"] == 1


@pytest.mark.parametrize("wild_row, wild", [(0, 900), (1, 900), (10, 5), (25, -7), (48, 10 ** 9),
                                             # one digit flipped upwards (+2..+5), at the first row too
                                             (21, 26), (21, 23), (21, 24), (0, 5), (0, 2), (47, 49)])
def test_a_wild_tick_anywhere_loses_only_its_row(tmp_path, wild_row, wild):
    lines = adc_lines()
    fields = lines[wild_row + 1].split(",")
    lines[wild_row + 1] = ",".join([str(wild)] + fields[1:])
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [wild_row + 2]
    assert entry["rows_kept"] == N - 1


def test_a_burst_of_three_wild_ticks_loses_only_those_rows(tmp_path):
    lines = adc_lines()
    for k, tick in zip(range(11, 14), (70000, 70001, 70002)):
        lines[k] = f"{tick},{10000 + k},{20000 + k},{13000 + k}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(12, "tick_jump"), (13, "tick_jump"), (14, "tick_jump")]


@pytest.mark.parametrize("offset_ms", [0.4, -0.3, 0.5, 0.12])
def test_daq_clock_offset_is_aligned_to_the_grid(tmp_path, offset_ms):
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000 + offset_ms / 1000 + 1.0:.7f},5,50,{0.1 * (k % 50):.3f}"
                                        for k in range(200)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 200 and entry["rows_quarantined"] == 0
    np.testing.assert_array_equal(np.diff(result.sample), 1)
    warned(entry, "ms off the 1000 Hz grid")


def test_daq_clock_offset_keeps_checking_the_grid(tmp_path):
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000 + 0.0004:.7f},5,50,0.1" for k in range(100)]
    lines[30] = "0.0297000,5,50,0.1"  # 0.3 ms before its aligned tick: beyond the tolerance
    result, entry = ingest(write(tmp_path, lines))
    assert result.quarantine == [(31, "off_sampling_grid", "t_s", "0.0297")]


@pytest.mark.parametrize("block_bytes", [None, 4096])
def test_a_daq_restarted_without_a_header_at_another_offset_keeps_its_new_recording(tmp_path, monkeypatch,
                                                                                    block_bytes):
    # the second recording's stamps (0.4 ms, then -0.3 ms off the grid) were all off the first one's grid: lost
    def recording(offset_ms, rows=300):
        return [f"{k / 1000 + offset_ms / 1000:.7f},5,50,{0.1 * ((k + offset_ms * 10) % 50):.3f}" for k in range(rows)]
    lines = ["t_s,v_V,i_mA,laser_mm"] + recording(0.0) + recording(0.4) + recording(-0.3)
    lines[450] = "0.0033000,5,50,0.1"  # one wild stamp near 0 amid the second recording: its row only
    if block_bytes:
        monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [451]
    assert entry["rows_kept"] == 899 and entry["gaps"]["count"] == 1  # the wild stamp's own tick
    np.testing.assert_array_equal(result.sample[:300], np.arange(300))
    np.testing.assert_array_equal(result.sample[-300:], np.arange(300))
    warned(entry, "+0.4 ms off the 1000 Hz grid")
    warned(entry, "-0.3 ms off the 1000 Hz grid")
    warned(entry, "started again near 0 without a header on 2 line(s) (line 302, 602)")


def drifting_lines(ppm, rows=20_000, decimals=7, offset_samples=0.3, start_s=2.0, ppm_change=0.0):
    """A physical-unit log from a DAQ whose sample step is ``ppm`` off 1 ms, stamped with ``decimals``; its rate
    changes steadily by ``ppm_change`` over the log (a crystal warming)."""
    curvature = ppm_change * 1e-6 / (2 * rows)
    return ["t_s,v_V,i_mA,laser_mm"] + [
        f"{(k * (1 + ppm * 1e-6) + curvature * k * k + offset_samples) / 1000 + start_s:.{decimals}f},5,50,"
        f"{0.1 * (k % 50):.3f}" for k in range(rows)]


@pytest.mark.parametrize("ppm,decimals", [(100, 7), (-200, 7), (150, 4), (50, 6)])
def test_a_drifting_daq_clock_is_followed_not_lost(tmp_path, ppm, decimals):
    # 20 s at 100 ppm drift 2 samples: an offset alone puts half the rows off the grid
    result, entry = ingest(write(tmp_path, drifting_lines(ppm, decimals=decimals)))
    assert entry["rows_kept"] == 20_000 and entry["rows_quarantined"] == 0, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.arange(2000, 22_000))
    assert abs(entry["clock"]["rate_error_ppm"] - ppm) < 1 and entry["clock"]["rate_followed"]
    warned(entry, "ppm off the run card's")  # the recent rows' rate: within 0.2 ppm from stamps at 0.1 ms


def test_a_clock_whose_rate_changes_is_followed(tmp_path):
    # +50 ppm rising to +170 over 100 s: one line through all rows bends 1 sample away from the late stamps
    # (a third of the rows lost, a fifth kept with wrong ticks); a fit on the recent rows follows it
    result, entry = ingest(write(tmp_path, drifting_lines(50, rows=100_000, ppm_change=120)))
    assert entry["rows_kept"] == 100_000, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.arange(2000, 102_000))
    # the recent rows' rate (170 ppm at the end, 146 weighted over the last 10^4 rows), not the average (110)
    assert entry["clock"]["rate_error_ppm"] > 135


def test_a_fast_clock_with_an_offset_keeps_its_first_stamp_on_its_nearest_tick(tmp_path):
    # 600 ppm carries the offset from 0.4 to 1.0 sample over the first 1000 rows (found by scripts/fuzz_ingest.py)
    result, entry = ingest(write(tmp_path, drifting_lines(600, rows=3000, offset_samples=0.4, start_s=0.0)))
    np.testing.assert_array_equal(result.sample, np.arange(3000))
    assert abs(entry["clock"]["offset_ms"] - 0.4) < 1e-6


def test_a_drifting_clock_keeps_checking_the_grid(tmp_path):
    lines = drifting_lines(120)
    lines[5000] = lines[5000].replace(lines[5000].split(",")[0],
                                      f"{(4999 * (1 + 120e-6) + 0.3 + 0.4) / 1000 + 2.0:.7f}")  # 0.4 sample late
    lines[12000] = "999.0000000,5,50,0.1"  # a corrupt stamp: its row only, and no pull on the fit
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(5001, "off_sampling_grid"), (12001, "tick_jump")]
    assert entry["rows_kept"] == 20_000 - 2 and abs(entry["clock"]["rate_error_ppm"] - 120) < 1


def test_a_drifting_clock_in_whole_ms_stamps_loses_no_row(tmp_path):
    # stamps rounded to the grid cannot show the drift: each stamp is its own tick (a skipped ms is a gap)
    result, entry = ingest(write(tmp_path, drifting_lines(100, decimals=3)))
    assert entry["rows_kept"] == 20_000 and not entry["clock"]["rate_followed"]
    assert entry["gaps"]["count"] == 2


def test_a_clock_rate_beyond_a_daq_clock_is_rejected(tmp_path):
    with pytest.raises(IngestError, match=r"clock runs \+3000 ppm off the run card's sample_rate_Hz = 1000") as exc:
        ingest(write(tmp_path, drifting_lines(3000, rows=2000)))
    assert exc.value.field == "t_s"


@pytest.mark.parametrize("block_bytes", [64, 4096])
def test_a_drifting_clock_gives_the_same_result_in_any_blocks(tmp_path, monkeypatch, block_bytes):
    lines = drifting_lines(-150, rows=3000)
    lines[1500] = "999.0000000,5,50,0.1"
    whole, whole_entry = ingest(write(tmp_path / "whole", lines))
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    blocks, entry = ingest(write(tmp_path / "blocks", lines))
    same_rows(blocks, whole)
    assert blocks.quarantine == whole.quarantine and entry == {**whole_entry, "file": entry["file"]}


# ---------------------------------------------------------------- habits repaired with a warning

def test_crlf_lines_are_read_by_the_plain_scanner():
    # the commonest CRLF line must not fall to the general scanner (CRLF ingest ran at 0.64 x pandas)
    slot = np.arange(4, dtype=np.int64)
    values = np.zeros((1, 4))
    for buf in (b"7,10000,20000,13000\r\n", b"7,10000,20000,13000\n"):
        end = reader._plain_line(np.frombuffer(buf, np.uint8), 0, ord(","), slot, values, 0)
        assert end == len(buf) and values.tolist() == [[7, 10000, 20000, 13000]]
    assert reader._plain_line(np.frombuffer(b"7,1,2,3\r7", np.uint8), 0, ord(","), slot, values, 0) == -1


def test_physical_unit_lines_are_read_by_the_decimal_scanner():
    # a DAQ's decimals must not fall to the general scanner (physical-unit ingest ran at 0.68 x pandas), nor
    # pandas' 17 digits; the other forms (over 18 digits, exponents, "5.", ".5", "+") are left to the general one
    slot = np.arange(4, dtype=np.int64)
    values = np.zeros((1, 4))
    for buf in (b"0.001,-0.0,123456789012.345,00.5\r\n", b"0.001,-0.0,123456789012.345,00.5\n",
                b"0.30000000000000004,-12.345678901234567,5.1234567890123457,123456789012345678\n"):
        end = reader._decimal_line(np.frombuffer(buf, np.uint8), 0, ord(","), ord("."), slot, values, 0)
        expected = [float(f) for f in buf.decode().strip().split(",")]
        assert end == len(buf) and values[0].tolist() == expected
        assert (np.signbit(values[0]) == np.signbit(expected)).all()
    for odd in (b"1234567890123456.789", b"1.5e3", b"5.", b".5", b"+1.5", b"-"):
        buf = b"1.0,2.0,3.0," + odd + b"\n"
        assert reader._decimal_line(np.frombuffer(buf, np.uint8), 0, ord(","), ord("."), slot, values, 0) == -1, odd


def test_crlf_line_ends(tmp_path):
    result, entry = ingest(write_bytes(tmp_path, text(adc_lines(), end="\r\n")))
    same_rows(result, clean(tmp_path))
    warned(entry, "CRLF line ends on 50 line(s)")


@pytest.mark.parametrize("header_too", [True, False])
def test_trailing_delimiter(tmp_path, header_too):
    lines = [line + "," if (k or header_too) else line for k, line in enumerate(adc_lines())]
    result, entry = ingest(write(tmp_path, lines))
    same_rows(result, clean(tmp_path))
    warned(entry, "trailing delimiter dropped")


def test_semicolon_delimiter_and_decimal_comma(tmp_path):
    lines = [line.replace(",", ";").replace(".", ",") for line in physical_lines()]
    result, entry = ingest(write(tmp_path, lines))
    reference, _ = ingest(write(tmp_path / "dot", physical_lines()))
    same_rows(result, reference)
    warned(entry, "delimiter ';'")
    warned(entry, "decimal comma")


def test_a_comma_file_of_quoted_decimal_comma_numbers_is_rejected_saying_so(tmp_path):
    # LibreOffice's CSV export in a German locale with ',' as the separator: "0,000","5,000",... Every row was
    # quarantined non_numeric with a hint naming t_s only (review rev14g G4)
    quoted = [physical_lines()[0]] + [",".join(f'"{f}"' for f in line.replace(".", "#").split(",")).replace("#", ",")
                                      for line in physical_lines()[1:]]
    with pytest.raises(IngestError, match=r'line 2: numbers with a decimal comma in quotes \("0,000"\).*\';\''):
        ingest(write(tmp_path / "de", quoted))
    # a ',' file whose text column holds a quoted "1,5" now and then is read as it is
    lines = [physical_lines()[0] + ",note"] + [line + (',"1,5"' if k == 3 else ",ok")
                                               for k, line in enumerate(physical_lines()[1:])]
    result, entry = ingest(write(tmp_path / "note", lines))
    assert entry["rows_kept"] == N
    # ... and so is one whose ignored column holds a quoted pair on every row (pins "2,3": review rev14h H2)
    lines = [physical_lines()[0] + ",pins"] + [line + ',"2,3"' for line in physical_lines()[1:]]
    result, entry = ingest(write(tmp_path / "pins", lines))
    assert entry["rows_kept"] == N


def test_decimal_comma_file_does_not_read_a_point_as_a_decimal_mark(tmp_path):
    lines = [line.replace(",", ";").replace(".", ",") for line in physical_lines()]
    lines[7] = "0,006;1.234;50,06;0,6"  # a thousands separator in a decimal-comma export: not 1.234
    result, _ = ingest(write(tmp_path, lines))
    assert result.quarantine == [(8, "non_numeric", "v_V", "1.234")]


def test_tab_delimiter(tmp_path):
    result, entry = ingest(write(tmp_path, [line.replace(",", "\t") for line in adc_lines()]))
    same_rows(result, clean(tmp_path))
    warned(entry, "delimiter '\\t'")


def test_quoted_fields(tmp_path):
    lines = [",".join(f'"{f}"' for f in line.split(",")) for line in adc_lines()]
    result, entry = ingest(write(tmp_path, lines))
    same_rows(result, clean(tmp_path))
    warned(entry, "quotes around fields removed on 50 line(s)")


def test_comment_blank_and_repeated_header_lines_are_not_rows(tmp_path):
    lines = adc_lines()
    lines.insert(1, "# logger v2.1, started 2026-03-01 10:00")
    lines.insert(10, "")
    lines.insert(30, "sample,v_adc,i_adc,laser_adc")  # a logger that restarted into the same file
    result, entry = ingest(write(tmp_path, lines))
    same_rows(result, clean(tmp_path), segments=False)  # the repeated header starts a segment, a clean log has one
    np.testing.assert_array_equal(result.segment, np.repeat([0, 1], [27, N - 27]))
    assert entry["rows_in"] == N
    warned(entry, "1 comment line(s) skipped (line 2)")
    warned(entry, "1 blank line(s) skipped (line 11)")
    warned(entry, "1 repeated header (logger restart: a new segment) line(s) skipped (line 31)")


# ---------------------------------------------------------------- quarantined row by row

@pytest.mark.parametrize("token", ["inf", "-inf", "Infinity", "1e400"])
def test_infinities_are_out_of_range(tmp_path, token):
    lines = physical_lines()
    lines[4] = f"0.003,5.003,{token},0.3"
    result, _ = ingest(write(tmp_path, lines))
    assert result.quarantine[0][:3] == (5, "out_of_physical_range", "i_mA")


def test_last_line_without_line_end_is_never_kept(tmp_path):
    data = text(adc_lines())[:-1]  # "49,10049,20049,13049" with no line end: cut off, or complete?
    result, entry = ingest(write_bytes(tmp_path, data))
    assert [r[:2] for r in result.quarantine] == [(N + 1, "malformed_row")]
    assert "no line end" in result.quarantine[0][3] and entry["rows_kept"] == N - 1


def long_physical_lines(n=N):
    """A physical-unit log as pandas' ``to_csv`` writes float64 (repr: up to 17 significant digits)."""
    return ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000!r},{5 + k / 3!r},{50 + k / 7!r},{k / 11!r}" for k in range(n)]


def read_notes(path):
    """The reader's notes of a CSV log, its chunks all read."""
    _, notes, chunks = reader.iter_csv(path)
    return notes, list(chunks)


@pytest.mark.parametrize("index", [False, True])
def test_a_pandas_to_csv_physical_log_is_read_exactly_on_the_fast_path(tmp_path, index):
    # pandas' to_csv of float64 columns writes up to 17 significant digits (0.30000000000000004), and exponents
    # (3.2e-06): each such line went to the reference path, 0.011 x pandas.read_csv; now it stays on the compiled
    # scanner, each value float() of its field bit for bit (its index column, unnamed, is ignored)
    import pandas as pd

    rng = np.random.default_rng(3)
    k = np.arange(3000)
    laser_mm = rng.uniform(-0.9, 10.9, k.size) * np.where(k % 7 == 0, 1e-6, 1.0)
    frame = pd.DataFrame({"t_s": k / 1000, "v_V": rng.uniform(0, 29, k.size), "i_mA": rng.uniform(0, 299, k.size),
                          "laser_mm": laser_mm})
    path = write(tmp_path, [])
    frame.to_csv(path, index=index)
    rows = [line.split(",")[int(index):] for line in path.read_text().splitlines()[1:]]
    assert any(len(f.lstrip("-").replace(".", "")) >= 17 for r in rows for f in r)  # the long numbers are there
    assert any("e-" in f for r in rows for f in r)
    notes, chunks = read_notes(path)
    assert notes.slow_lines == 0
    values = np.concatenate([c.values for c in chunks])
    expected = np.array([[float(f) for f in r] for r in rows])
    np.testing.assert_array_equal(values, expected)
    assert (np.signbit(values) == np.signbit(expected)).all()
    result, entry = ingest(path)
    assert entry["rows_kept"] == k.size
    np.testing.assert_array_equal(result.sample, k)
    for column, name in (("v_V", "v_V"), ("i_mA", "i_mA"), ("d_mm", "laser_mm")):
        np.testing.assert_array_equal(getattr(result, column), frame[name].to_numpy())


@pytest.mark.parametrize("field, reason", [
    ("0.30000000000000004e", "non_numeric"),  # an exponent damaged: no digits
    ("0.30000000000000004e+", "non_numeric"),
    ("1.0000000000000000.4", "non_numeric"),  # two decimal marks
    ("0.3000000000000000x4", "non_numeric"),  # a letter in the digits
    ("12345678901234567.", "out_of_physical_range"),  # a bare decimal mark: the reference path decides
    ("1" * 400, "out_of_physical_range"),  # 400 digits: past LONG_NUMBER_BYTES, float() reads inf
    ("--0.30000000000000004", "non_numeric"),
    ("0.30000000000000004-", "non_numeric"),
])
def test_numbers_the_long_number_path_refuses_keep_their_verdicts(tmp_path, field, reason):
    # the long-number path takes the reference path's grammar only: anything else is left to it, with its verdict
    lines = long_physical_lines()
    fields = lines[11].split(",")
    fields[1] = field
    lines[11] = ",".join(fields)
    path = write(tmp_path, lines)
    notes, _ = read_notes(path)
    assert notes.slow_lines == 1  # the damaged line alone; the other lines' long numbers are the scanner's
    result, entry = ingest(path)
    assert [r[:3] for r in result.quarantine] == [(12, reason, "v_V")]
    assert entry["rows_kept"] == N - 1


def test_hex_and_underscore_numbers_are_not_numbers(tmp_path):
    lines = adc_lines()
    lines[3], lines[4] = "2,0x2712,20002,13002", "3,10_003,20003,13003"
    result, _ = ingest(write(tmp_path, lines))
    assert [r[:3] for r in result.quarantine] == [(4, "non_numeric", "v_adc"), (5, "non_numeric", "v_adc")]


# ---------------------------------------------------------------- rejected as a file, clearly

@pytest.mark.parametrize("data, message", [
    ("\ufeff" + "\n".join(adc_lines()) + "\n", "UTF-16"),
    ("\r".join(adc_lines()) + "\r", "CR only"),
])
def test_files_rejected_with_a_clear_message(tmp_path, data, message):
    encoded = data.encode("utf-16-le") if message == "UTF-16" else data.encode()
    if message == "UTF-16":
        encoded = b"\xff\xfe" + encoded[2:]
    with pytest.raises(IngestError, match=message) as exc:
        ingest(write_bytes(tmp_path, encoded))
    assert exc.value.line == 1


def test_duplicate_column_is_rejected(tmp_path):
    lines = [line + ",1" if k else line + ",v_adc" for k, line in enumerate(adc_lines())]
    with pytest.raises(IngestError, match="column v_adc appears 2 times") as exc:
        ingest(write(tmp_path, lines))
    assert exc.value.field == "v_adc"


# ---------------------------------------------------------------- streaming: the same result in any blocks

@pytest.mark.parametrize("block_bytes", [7, 64, 300, 4096])
def test_result_does_not_depend_on_the_block_size(tmp_path, monkeypatch, block_bytes):
    lines = adc_lines(400)
    lines[21] = "2000000,10020,20020,13020"
    lines[100], lines[101] = lines[101], lines[100]
    lines[200] = "199,abc,1,2"
    lines.insert(300, "")
    whole, whole_entry = ingest(write(tmp_path / "whole", lines))
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    blocks, entry = ingest(write(tmp_path / "blocks", lines))
    same_rows(blocks, whole)
    assert blocks.quarantine == whole.quarantine and entry == {**whole_entry, "file": entry["file"]}


def test_one_stray_comma_does_not_make_a_tab_file_decimal_comma(tmp_path):
    lines = [line.replace(",", "\t") for line in physical_lines()]
    lines[9] = lines[9].replace(".", ",", 1)
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == N - 1 and result.quarantine[0][:2] == (10, "non_numeric")


def test_an_unclosed_quote_costs_only_its_line(tmp_path):  # found by scripts/fuzz_ingest.py
    lines = [",".join(f'"{f}"' for f in line.split(",")) for line in adc_lines()]
    lines[1] = '"0'
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(2, "malformed_row")] and entry["rows_kept"] == N - 1
    np.testing.assert_array_equal(result.lines, np.arange(3, N + 2))


def test_a_gap_does_not_fake_the_time_step_of_a_short_log(tmp_path):  # found by scripts/fuzz_ingest.py
    lines = physical_lines(5)
    lines[3] += "\x00" + lines.pop(4)  # a lost line end: stamps 0, 1 and 4 ms remain (steps of 1 and 3 ms)
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(4, "malformed_row")] and entry["rows_kept"] == 3


def test_one_damaged_stamp_does_not_fake_the_time_step_of_a_short_log(tmp_path):  # found by scripts/fuzz_ingest.py
    lines = ["t_s,v_V,i_mA,laser_mm", "0.00004000,5,50,0.1", "0.0014000,5,50,0.1", "0.0024000,5,50,0.1"]
    result, entry = ingest(write(tmp_path, lines))  # 0.0004 with a digit inserted: steps of 1.36 and 1.0 ms
    assert entry["rows_kept"] + entry["rows_quarantined"] == 3 and entry["rows_kept"] >= 2


def test_swapped_rows_do_not_fake_the_time_step_of_a_short_log(tmp_path):  # found by scripts/fuzz_ingest.py
    lines = physical_lines(3)
    lines[1], lines[2] = lines[2], lines[1]
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(3, "tick_out_of_order")] and entry["rows_kept"] == 2


@pytest.mark.parametrize("before, after", [(30, 3000), (3000, 2000)])
def test_logger_restart_with_a_counter_reset_starts_a_new_segment(tmp_path, before, after):
    # a repeated header, then the counter from 0 again: two recordings, both kept, never one segment
    lines = adc_lines(before) + adc_lines(after)
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == before + after and entry["rows_quarantined"] == 0, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(before), np.arange(after)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(before), np.ones(after)])
    np.testing.assert_array_equal(result.lines[before:], before + 3 + np.arange(after))
    warned(entry, f"1 repeated header (logger restart: a new segment) line(s) skipped (line {before + 2})")


def test_logger_restart_in_a_physical_unit_log_starts_a_new_segment(tmp_path):
    # the stamps start again from 0 s: the clock is fitted on the first recording, the second is its own segment
    result, entry = ingest(write(tmp_path, physical_lines(30) + physical_lines(100)))
    assert entry["rows_kept"] == 130, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(30), np.arange(100)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(30), np.ones(100)])


def offset_lines(n, offset_ms):
    return ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000 + offset_ms / 1000:.7f},5,50,{0.1 * (k % 50):.3f}"
                                        for k in range(n)]


@pytest.mark.parametrize("first_ms, second_ms", [(0.4, 0.0), (0.0, -0.3)])
@pytest.mark.parametrize("block_bytes", [None, 97])
def test_a_restarted_daq_clock_is_aligned_afresh(tmp_path, monkeypatch, first_ms, second_ms, block_bytes):
    # a DAQ started again (a repeated header) puts its first stamp anywhere on the grid: the second recording
    # keeps its rows (it lost all of them as off_sampling_grid to the first recording's offset)
    if block_bytes:
        monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    result, entry = ingest(write(tmp_path, offset_lines(30, first_ms) + offset_lines(1200, second_ms)))
    assert entry["rows_kept"] == 1230 and entry["rows_quarantined"] == 0, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(30), np.arange(1200)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(30), np.ones(1200)])
    warned(entry, f"{first_ms or second_ms:+.4g} ms off the 1000 Hz grid")


# ---------------------------------------------------------------- the review of issue 14 (round 5)

@pytest.mark.parametrize("lines", [adc_lines, physical_lines])
def test_a_repeated_header_in_another_column_order_takes_its_own_mapping(tmp_path, lines):
    # exports of two loggers joined: the second header's columns in another order were read with the first
    # mapping (v and i swapped, kept silently)
    first, second = lines(30), lines(40)
    order = [0, 2, 1, 3]
    swapped = [",".join(line.split(",")[k] for k in order) for line in second]
    result, entry = ingest(write_bytes(tmp_path, text(first + swapped, "\r\n")))
    expected, _ = ingest(write(tmp_path / "same", first + second))
    warned(entry, "CRLF line ends on 70 line(s)")  # the lines read again after the header counted once
    same_rows(result, expected)
    np.testing.assert_array_equal(result.segment, expected.segment)
    assert entry["rows_kept"] == 70, entry["reasons"]
    warned(entry, "a repeated header in another column order")


@pytest.mark.parametrize("wild_stamp", ["0.026", "0.023"])
def test_a_time_stamp_flipped_upwards_loses_only_its_row(tmp_path, wild_stamp):
    lines = physical_lines()
    lines[22] = wild_stamp + lines[22][len("0.021"):]
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(23, "tick_jump")]
    np.testing.assert_array_equal(result.sample, np.delete(np.arange(N), 21))


def _adc_rows(ticks, base=10000):
    return [f"{k},{base + k % 1000},{20000 + k % 1000},{13000 + k % 1000}" for k in ticks]


@pytest.mark.parametrize("before, after", [
    (range(2 ** 16 - 20, 2 ** 16), range(0, 30)),        # a 16-bit counter wrapped
    (range(2 ** 32 - 20, 2 ** 32), range(0, 30)),        # a 32-bit one
    (range(0, 100), range(0, 100)),                      # a logger restarted without writing a header
    (range(0, 5), range(1, 100)),                        # ... after a short first recording, counting from 1
])
def test_a_counter_started_again_near_zero_is_a_new_segment(tmp_path, before, after):
    # the rows after the fall were quarantined one by one as out of order (the rest of the log lost)
    # (a restarted logger measures anew: v_adc 11000 on)
    result, entry = ingest(write(tmp_path, adc_lines(0)[:1] + _adc_rows(before) + _adc_rows(after, 11000)))
    assert entry["rows_quarantined"] == 0, entry["reasons"]
    np.testing.assert_array_equal(result.sample, np.r_[np.array(before), np.array(after)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(len(before)), np.ones(len(after))])
    warned(entry, f"the counter started again near 0 without a header on 1 line(s) (line {len(before) + 2})")


def test_a_block_sent_again_stays_out_of_order(tmp_path):
    # a fall to anywhere but near 0 is not a restart: those rows are already kept
    result, entry = ingest(write(tmp_path, adc_lines(0)[:1] + _adc_rows(range(0, 50)) + _adc_rows(range(30, 50))
                                 + _adc_rows(range(50, 80))))
    assert entry["reasons"] == {"tick_out_of_order": 19, "duplicate_tick": 1}
    np.testing.assert_array_equal(result.sample, np.arange(80))


def test_a_header_on_the_line_of_a_row_cut_off_starts_the_new_recording(tmp_path):
    # power lost mid-line, the logger restarted and wrote its header on the same line
    data = text(adc_lines(30)).rstrip(b"\n")[:-4] + text(adc_lines(20))
    result, entry = ingest(write_bytes(tmp_path, data))
    assert entry["rows_kept"] == 49 and entry["reasons"] == {"malformed_row": 1}, entry["reasons"]
    assert result.quarantine[0][:2] == (31, "malformed_row") and "cut off by a repeated header" in result.quarantine[0][3]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(29), np.arange(20)])
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(29), np.ones(20)])
    assert not any("without a header" in w for w in entry["warnings"])


@pytest.mark.parametrize("last, kept, reasons", [
    ("sample,v_adc,i_adc,laser_adc", 49, {"malformed_row": 1}),  # the last header starts the new recording
    ("v_adc,sample,i_adc,laser_adc", 49, {"malformed_row": 1}),  # ... in its own column order
    ("i_adc,laser_adc,v_adc", 49, {"malformed_row": 1}),  # no header in the rest: one malformed row, no restart
])
def test_a_line_of_repeated_column_names_is_searched_in_work_linear_in_its_length(tmp_path, monkeypatch, last, kept,
                                                                                    reasons):
    # damage: a row cut off, then the names over and over (a logger looping on its header). A header was looked
    # for at each name, each try parsing the rest of the line: quadratic (a 1 MiB line, the longest one read,
    # took hours); only the places where the rest holds each column name once at most (and all but one) can
    # start a header, so the line is parsed a few times, whatever its length
    parsed = []
    parse_line = reader._parse_line
    monkeypatch.setattr(reader, "_parse_line", lambda raw, fmt: parsed.append(len(raw)) or parse_line(raw, fmt))
    lines = adc_lines()
    lines[11] = "10,10010," + ",".join(["sample,v_adc,i_adc,laser_adc"] * 1000 + [last])
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == kept and entry["reasons"] == reasons, entry["reasons"]
    assert result.quarantine[0][:2] == (12, "malformed_row")
    np.testing.assert_array_equal(result.segment, np.r_[np.zeros(10), np.ones(39)])  # a restart, or the gap
    restarted = last != "i_adc,laser_adc,v_adc"
    assert ("cut off by a repeated header" in result.quarantine[0][3]) == restarted, result.quarantine[0][3][:200]
    assert sum(parsed) <= 3 * len(lines[11]), (len(parsed), sum(parsed))


def test_a_physical_log_short_of_good_rows_is_held_in_bounded_memory(tmp_path, monkeypatch):
    # every chunk was held until 1000 good rows came (a 41 MB log of few good rows: 695 MB)
    from smasense.logs import validate
    from logfiles import CARD, SETTINGS

    lines = physical_lines(600)
    for k in range(1, len(lines)):
        if k % 10 >= 3:  # seven rows in ten out of range
            lines[k] = lines[k].split(",")[0] + ",99,50,0.1"
    path = write(tmp_path, lines)
    expected, _ = ingest(path)
    monkeypatch.setattr(reader, "BLOCK_BYTES", 256)
    monkeypatch.setattr(validate, "CLOCK_WAIT_MAX_ROWS", 64, raising=False)
    fmt, _, chunks = reader.open_log(path)
    v = validate.Validator(fmt, CARD, SETTINGS.sample_rate_Hz, SETTINGS.physical_range)
    sample = []
    for chunk in chunks:
        sample.append(v.feed(chunk)[0]["sample"])
        assert sum(len(c[1]) for c in v.waiting) < 64 + 20, "rows held past the bound"
    sample.append(v.finish()[0]["sample"])
    np.testing.assert_array_equal(np.concatenate(sample), expected.sample)


@pytest.mark.parametrize("wild", [2 ** 53 + 1, 2 ** 53])
def test_a_tick_at_or_beyond_2_53_is_out_of_range_however_it_rounds(tmp_path, wild):
    # 2^53 + 1 is read as the float 2^53: it was kept as the tick 2^53
    good = [2 ** 53 - 4, 2 ** 53 - 3, 2 ** 53 - 2, 2 ** 53 - 1]
    result, entry = ingest(write(tmp_path, adc_lines(0) + _adc_rows(good) + [f"{wild},10000,20000,13000"]))
    assert [r[:2] for r in result.quarantine] == [(6, "tick_out_of_range")]
    assert result.sample.tolist() == good


@pytest.mark.parametrize("rows, end", [(300, b""), (300, b"\r\n"), (60000, b"")])
def test_rows_ended_by_cr_alone_behind_the_header_are_rejected(tmp_path, rows, end):
    # the rows were one line: one malformed row counted (rows_in = 1), the others counted nowhere
    data = b"sample,v_adc,i_adc,laser_adc\r\n" + text(_adc_rows(range(rows)), "\r").rstrip(b"\r") + end
    with pytest.raises(IngestError, match="line 2: lines end in CR only"):
        ingest(write_bytes(tmp_path, data))
    # one lost LF of a CRLF file (two rows on a line) is one malformed row, not a rejected file
    lines = text(adc_lines(), "\r\n")
    at = lines.index(b"\r\n", 200)
    result, entry = ingest(write_bytes(tmp_path / "one", lines[:at + 1] + lines[at + 2:]))
    assert entry["reasons"] == {"malformed_row": 1} and entry["rows_kept"] == N - 2


def test_repairs_on_the_reference_path_are_warnings_as_on_the_scanner(tmp_path):
    # tabs after the delimiters, spaces in the header's names, quoted fields with inner spaces and CRLF send a
    # line to the reference path: its repairs were not counted
    lines = ['"sample", v_adc ,i_adc,laser_adc'] + [f'{k},\t{10000 + k},"  {20000 + k} ",{13000 + k}'
                                                  for k in range(N)]
    result, entry = ingest(write_bytes(tmp_path, text(lines, "\r\n")))
    same_rows(result, clean(tmp_path))
    for words in ("spaces or quotes around the header's names removed", f"tabs around fields stripped on {N}",
                  f"spaces before numbers stripped on {N} line(s)", f"spaces after numbers stripped on {N} line(s)",
                  f"CRLF line ends on {N + 0} line(s)",
                  f"quotes around fields removed on {N} line(s)"):
        warned(entry, words)


@pytest.mark.parametrize("long_line", [b"\x00" * (3 << 20), b"1" * (3 << 19), b"0, " + b" " * (3 << 19) + b"1,2,3"])
@pytest.mark.parametrize("block_bytes", [4096, 1 << 16, reader.BLOCK_BYTES])
def test_a_line_too_long_is_one_malformed_row_in_any_blocks(tmp_path, monkeypatch, long_line, block_bytes):
    # after a long line skipped, the complete last row was flagged cut off; a 1.5 MB line was read as a line
    # in an 8 MB block and skipped in smaller ones (another result)
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    lines = adc_lines()
    result, entry = ingest(write_bytes(tmp_path, text(lines[:21]) + long_line + b"\n" + text(lines[21:])))
    assert result.quarantine == [(22, "malformed_row", "", f"a line of over {reader.MAX_LINE_BYTES} bytes (a lost "
                                                           "line end?)")]
    assert entry["rows_kept"] == N


@pytest.mark.parametrize("first_lines, hint", [
    (["SAMPLE,V_ADC,I_ADC,LASER_ADC"], "case-sensitive"),
    (["Sample,V_adc,I_adc,Laser_adc"], "case-sensitive"),
    (["sample,v_adc [counts],i_adc [counts],laser_adc [counts]"], "units belong in the run card"),
    (["t_s [s],v_V [V],i_mA (mA),laser_mm [mm]"], "units belong in the run card"),
    (["sample|v_adc|i_adc|laser_adc"], "delimiter '|' is not read"),
    (["sample v_adc i_adc laser_adc"], "delimiter ' ' is not read"),  # was "units belong in the run card"
    (["# Logger XYZ v2", "sample,v_adc,i_adc,laser_adc"], "a preamble before it"),
    (["Rate: 1000 Hz", "sample,v_adc,i_adc,laser_adc"], "a preamble before it"),
])
def test_rejected_header_habits_say_what_to_change(tmp_path, first_lines, hint):
    # README "Raw-log format" documents each of these with its error
    with pytest.raises(IngestError, match="line 1: missing column") as exc:
        ingest(write(tmp_path, first_lines + adc_lines()[1:]))
    assert hint in str(exc.value)


# ---------------------------------------------------------------- the review of issue 14 (round 6)

@pytest.mark.parametrize("first", [b"20,abc", b"20,10020,200", b"sample,v_adc,i_adc,laser_adc", b"# resumed", b""])
@pytest.mark.parametrize("rows", [300, 60000])
def test_a_cr_only_section_is_rejected_whatever_its_first_part(tmp_path, first, rows):
    # only a section whose first three parts were clean rows was seen: behind a damaged row, a header, a comment or
    # an empty part the section was one malformed row, its hundreds of rows counted nowhere
    data = text(adc_lines(20)) + first + b"\r" + text(_adc_rows(range(21, 21 + rows)), "\r")
    with pytest.raises(IngestError, match="line 22: lines end in CR only"):
        ingest(write_bytes(tmp_path, data))


@pytest.mark.parametrize("glued", [[10, 11], [10, 12]])
def test_lost_line_ends_of_a_crlf_file_cost_their_lines_only(tmp_path, glued):
    # two adjacent lost LFs (three rows on one line; or two lines of two rows, one after the other) rejected the
    # whole file as a CR-only section
    lines = text(adc_lines(), "\r\n")
    for row in sorted(glued, reverse=True):  # the LF after data row `row` (line row + 2) lost
        at = lines.index(b"\r\n", lines.index(f"\n{row},".encode()) + 1)
        lines = lines[:at + 1] + lines[at + 2:]
    result, entry = ingest(write_bytes(tmp_path, lines))
    assert set(entry["reasons"]) == {"malformed_row"} and entry["rows_kept"] == N - 2 * len(glued) + (glued == [10, 11])
    assert all("rows on one line between CRs alone" in r[3] for r in result.quarantine)


@pytest.mark.parametrize("damaged_first, start", [(False, 5), (True, 5),
                                                   # from the highest tick a restart may start at: the rows its
                                                   # look-ahead reaches must all be remembered (HISTORY_TICKS)
                                                   (False, 16), (True, 16)])
def test_a_block_sent_again_near_zero_is_not_a_restart(tmp_path, damaged_first, start):
    # ticks 5..20 sent again after 49 (same values): they were kept as a new recording, and 50.. joined to it
    resent = _adc_rows(range(start, start + 16))
    if damaged_first:  # one value of its first row damaged: the rows after it still show the resend
        resent[0] = resent[0].replace(f"{10000 + start}", f"{10090 + start}")
    result, entry = ingest(write(tmp_path, adc_lines(0) + _adc_rows(range(50)) + resent + _adc_rows(range(50, 80))))
    assert entry["reasons"] == {"tick_out_of_order": 16} and not entry["gaps"]["count"]
    np.testing.assert_array_equal(result.sample, np.arange(80))
    np.testing.assert_array_equal(result.segment, 0)


@pytest.mark.parametrize("first, second, period", [(range(60), range(60), 1),       # restarted from 0
                                                   (range(60), range(1, 60), 1),    # restarted from 1
                                                   (range(65536), range(60), 1),    # a 16-bit counter wrapped
                                                   # a periodic signal wrapping: the same varying values at
                                                   # the same ticks, yet the counter went on +1 past 2^16 - 1
                                                   (range(65536), range(60), 64)])
def test_an_idle_rig_restarted_or_wrapped_without_a_header_keeps_its_new_recording(tmp_path, first, second,
                                                                                  period):
    # constant counts repeat the first recording's values: its second recording was lost as "a block sent again"
    idle = lambda ticks: [f"{t},{10000 + t % period},20000,13000" for t in ticks]
    result, entry = ingest(write(tmp_path, adc_lines(0) + idle(first) + idle(second)))
    assert entry["rows_quarantined"] == 0 and entry["rows_kept"] == len(first) + len(second)
    assert result.segment[-1] == 1
    warned(entry, f"the counter started again near 0 without a header on 1 line(s) (line {len(first) + 2})")


@pytest.mark.parametrize("after, lost", [([0, 900, *range(2, 60)], [900]),  # one wild value
                                         ([0, 1, *range(5, 60)], []),        # a real gap of 3
                                         ([0, 1, 2, 40, *range(4, 60)], [40])])
def test_a_wild_tick_or_a_gap_right_after_a_restart_costs_no_other_row(tmp_path, after, lost):
    # the restart needed all 8 rows after its first within 2 ticks a row: its first rows were lost
    result, entry = ingest(write(tmp_path, adc_lines(0) + _adc_rows(range(100)) + _adc_rows(after, 11000)))
    assert [r[3] for r in result.quarantine] == [str(x) for x in lost], result.quarantine
    kept = list(after)
    for x in lost:
        kept.remove(x)  # its first row only: the wild one
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(100), kept])
    steps = np.diff(kept)
    assert entry["gaps"]["missing_ticks"] == int(np.sum(steps[steps > 1] - 1))  # a wild row's own tick, or the gap
    warned(entry, "the counter started again near 0 without a header on 1 line(s) (line 102)")


@pytest.mark.parametrize("row, flipped", [(41, 42), (42, 41), (0, 1), (48, 49)])
def test_a_tick_flipped_onto_its_neighbours_keeps_the_real_row(tmp_path, row, flipped):
    # 41 -> 42 with 42 after it: the flipped row was kept as tick 42 and the real one quarantined as a duplicate
    lines = adc_lines()
    lines[row + 1] = f"{flipped}," + lines[row + 1].split(",", 1)[1]
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(row + 2, "duplicate_tick")]
    real = result.lines[result.sample == flipped]
    assert real.tolist() == [flipped + 2]  # the row of its own line, not the flipped one


def test_a_line_repeated_three_times_keeps_one(tmp_path):
    # its first copy was quarantined as a tick_jump
    lines = adc_lines()
    lines[21:21] = [lines[21]] * 2
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(23, "duplicate_tick"), (24, "duplicate_tick")]
    np.testing.assert_array_equal(result.sample, np.arange(N))


def test_a_wild_tick_before_a_restart_is_quarantined(tmp_path):
    # kept as a gap of 4950 ticks, the last row of the first recording
    result, entry = ingest(write(tmp_path, adc_lines(0) + _adc_rows(range(50)) + _adc_rows([5000])
                                 + _adc_rows(range(50), 11000)))
    assert result.quarantine == [(52, "tick_jump", "sample", "5000")]
    np.testing.assert_array_equal(result.sample, np.r_[np.arange(50), np.arange(50)])
    assert entry["gaps"]["count"] == 0


@pytest.mark.parametrize("lines", [adc_lines, physical_lines])
@pytest.mark.parametrize("block_bytes", [None, 37, 135])  # 37, 135: the header the last line of its block
def test_a_repeated_header_in_another_delimiter_takes_its_delimiter(tmp_path, monkeypatch, lines, block_bytes):
    # a ';' export (decimal comma) joined behind a ',' one: every row after its header was a malformed row
    other = [line.replace(",", ";").replace(".", ",") for line in lines(40)]
    expected, _ = ingest(write(tmp_path / "same", lines(30) + lines(40)))
    if block_bytes:  # its decimal mark found from the same bytes in any blocks
        monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    result, entry = ingest(write(tmp_path, lines(30) + other))
    assert entry["rows_kept"] == 70, entry["reasons"]
    same_rows(result, expected)
    np.testing.assert_array_equal(result.segment, expected.segment)
    warned(entry, "a repeated header with the delimiter ';'")


@pytest.mark.parametrize("after, kept", [([0, 1], True), ([0], False)])
def test_a_restart_in_the_last_two_rows_is_kept_a_single_low_tick_is_not(tmp_path, after, kept):
    # a restart needed two rows after its first: one in the log's last two rows was quarantined
    result, entry = ingest(write(tmp_path, adc_lines(0) + _adc_rows(range(50)) + _adc_rows(after, 11000)))
    assert entry["rows_kept"] == 50 + kept * len(after)
    assert entry["reasons"] == ({} if kept else {"tick_out_of_order": 1})


@pytest.mark.parametrize("error_value, reason", [("#N/A", "missing_value"), ("#VALUE!", "non_numeric"),
                                                 ("#DIV/0!", "non_numeric"), ("#NAME?", "non_numeric")])
def test_a_spreadsheet_error_in_the_first_column_is_a_row_not_a_comment(tmp_path, error_value, reason):
    # the row began with '#' and was skipped as a comment: it vanished from rows_in
    lines = adc_lines()
    lines[11] = f"{error_value},10010,20010,13010"
    lines.insert(5, "# a comment, still one")
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_in"] == N and [r[:3] for r in result.quarantine] == [(13, reason, "sample")]


@pytest.mark.parametrize("second", [";", "\t"])
def test_the_sep_line_of_a_joined_export_in_another_delimiter_is_skipped(tmp_path, second):
    # its 'sep=;' line was quarantined as a malformed row (one of the same delimiter was skipped, counted)
    first = ["sep=,", *adc_lines(30)]
    joined = [f"sep={second}", *(line.replace(",", second) for line in adc_lines(30))]
    result, entry = ingest(write(tmp_path, first + joined))
    assert entry["rows_in"] == entry["rows_kept"] == 60 and result.quarantine == []
    warned(entry, "1 Excel 'sep=' (of exports joined?) line(s) skipped (line 33)")


@pytest.mark.parametrize("block_bytes", [None, 64])
def test_a_per_line_repair_where_the_file_has_no_such_habit_quarantines_the_row(tmp_path, monkeypatch, block_bytes):
    # a last digit flipped into ',' and a first one into ' ' were "repaired": kept with laser 1301 and 3023 counts
    lines = adc_lines()
    lines[13] = "12,10012,20012,1301,"
    lines[24] = "23,10023,20023, 3023"
    if block_bytes:
        monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    result, entry = ingest(write(tmp_path, lines))
    assert [(r[0], r[1], r[3].split(" where")[0]) for r in result.quarantine] == [
        (14, "malformed_row", "a trailing delimiter"), (15 + 10, "malformed_row", "a space before laser_adc")]
    # where the file's rows have the habit, the same lines are repaired
    habit = [line + "," for line in adc_lines()]
    habit[13] = "12,10012,20012,13012,"
    result, entry = ingest(write(tmp_path / "habit", habit))
    assert entry["rows_kept"] == N and result.quarantine == []


@pytest.mark.parametrize("block_bytes", [None, 65536])
def test_a_long_line_whose_cr_only_rows_start_after_its_first_4kb_is_rejected_in_any_blocks(tmp_path, monkeypatch,
                                                                                           block_bytes):
    # rejected when the line fitted a block, one malformed row when it was skipped (its first 4 KB looked at only)
    data = (text(adc_lines(20)) + b"x" * 5000 + b"\r" + text(_adc_rows(range(20, 60000)), "\r") + b"\n"
            + text(_adc_rows(range(60000, 60050))))
    if block_bytes:
        monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes)
    with pytest.raises(IngestError, match="line 22: lines end in CR only"):
        ingest(write_bytes(tmp_path, data))


def test_iso_date_times_in_t_s_are_said_for_the_file(tmp_path):
    # every row was quarantined non_numeric with no file-level word of why
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"2026-12-13T10:00:{k / 1000:06.3f},5.0,50.0,1.0" for k in range(100)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 0 and entry["reasons"] == {"non_numeric": 100}
    warned(entry, "t_s: not a number on 100 of 100 rows (first line 2: '2026-12-13T10:00:00.000'): a date-time?")


def test_the_clock_of_a_log_short_of_good_rows_is_fitted_on_the_bounded_rows_only(tmp_path, monkeypatch):
    # the fit took good rows from past the first CLOCK_WAIT_MAX_ROWS rows (those of the chunk that crossed it)
    from smasense.logs import validate

    lines = ["t_s,v_V,i_mA,laser_mm"]
    for k in range(200):
        if k < 64:  # two good rows in 16, on the grid; the others out of range
            lines.append(f"{k / 1000:.7f},{5 if k % 16 < 2 else 99},50,0.1")
        else:  # every row good, 0.2 ms late: within the tolerance of the first rows' grid
            lines.append(f"{k / 1000 + 0.0002:.7f},5,50,0.1")
    monkeypatch.setattr(reader, "BLOCK_BYTES", 512)
    monkeypatch.setattr(validate, "CLOCK_WAIT_MAX_ROWS", 64)
    result, entry = ingest(write(tmp_path, lines))
    assert entry["clock"]["offset_ms"] == 0.0 and entry["rows_kept"] == 8 + 136


def _adc_rows_with(ticks, delimiter=",", end=""):
    return [delimiter.join(str(x) for x in (k, 10000 + k, 20000 + k, 13000 + k)) + end for k in ticks]


@pytest.mark.parametrize("block_bytes", [None, 97, 4096])
def test_a_second_export_joined_on_is_judged_by_its_own_habits(tmp_path, monkeypatch, block_bytes):
    # the second export's every row was quarantined ("a space in a field where the file's rows have none"): its
    # habits were judged on the first export's rows; and a damaged space in an export without spaces was repaired
    # where the other export had them
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    first = adc_lines(1200)
    spaced = ["sample, v_adc, i_adc, laser_adc", *_adc_rows_with(range(100), ", ")]
    trailing = ["sample,v_adc,i_adc,laser_adc,", *_adc_rows_with(range(100), end=",")]
    result, entry = ingest(write(tmp_path, first + spaced + trailing))
    assert entry["rows_kept"] == 1400 and result.quarantine == []
    warned(entry, "per-line repair habits judged afresh after a repeated header on 2 line(s) (line 1202, 1303)")
    damaged = spaced + adc_lines(50)
    damaged[101 + 1 + 23] = "23,10023,20023, 3023"  # in the export without spaces: a digit damaged into a space
    result, entry = ingest(write(tmp_path / "damaged", damaged))
    assert [(r[0], r[1]) for r in result.quarantine] == [(126, "malformed_row")]
    assert entry["rows_kept"] == 149


@pytest.mark.parametrize("block_bytes", [None, 64])
def test_spaces_in_an_ignored_text_column_are_no_damage(tmp_path, monkeypatch, block_bytes):
    # a row whose note held a space and a comma or quote (read by the reference path) was quarantined as "a space
    # in a field where the file's rows have none"; a space damaging a read field still is
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    notes = {5: '"heater on, fan off"', 15: 'heater "on"', 25: " heater on", 35: '"spaces, "" and quotes"'}
    lines = ["sample,v_adc,i_adc,laser_adc,note"] + [f"{row},{notes.get(k, '')}"
                                                     for k, row in enumerate(_adc_rows_with(range(N)))]
    lines[1 + 40] = "40,10040,20040, 3040,"
    result, entry = ingest(write(tmp_path, lines))
    assert [(r[0], r[1], r[3].split(" where")[0]) for r in result.quarantine] == [
        (42, "malformed_row", "a space before laser_adc")]
    assert entry["rows_kept"] == N - 1


def test_a_file_joined_with_itself_is_said(tmp_path):
    # the same export twice behind a repeated header (cat a.csv a.csv): every row kept twice without a word
    rows = [f"{k},{10000 + 7 * k % 300},{20000 + 11 * k % 500},{13000 + 13 * k % 700}" for k in range(N)]
    lines = ["sample,v_adc,i_adc,laser_adc", *rows]
    result, entry = ingest(write(tmp_path, lines + lines))
    assert entry["rows_kept"] == 2 * N
    warned(entry, f"the recording from line {N + 3} (after a repeated header) begins with the same rows")
    other = [f"{k},{10001 + 7 * k % 300},{20000 + 11 * k % 500},{13000 + 13 * k % 700}" for k in range(N)]
    result, entry = ingest(write(tmp_path / "new", lines + lines[:1] + other))  # a restart measuring anew
    assert not any("joined on twice" in w for w in entry["warnings"])


@pytest.mark.parametrize("block_bytes", [None, 128])
def test_fixed_width_columns_padding_a_few_rows_are_a_habit(tmp_path, monkeypatch, block_bytes):
    # printf("%5d"): a laser channel rarely below 10000 counts is padded on those rows only (5 % of them): each was
    # quarantined as "a space in a field where the file's rows have none" (and split the run into 100 segments)
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [
        f"{k},{10000 + k % 300},{20000 + k % 400},{9000 + k % 7 if k % 20 == 0 else 13000 + k % 700:5d}"
        for k in range(2000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 2000 and entry["gaps"]["count"] == 0
    warned(entry, "spaces before numbers stripped on 100 line(s)")
    assert result.d_mm[0] < result.d_mm[1]  # 9000 counts, read as such


@pytest.mark.parametrize("block_bytes", [None, 128])
def test_all_padded_fixed_width_columns_are_a_habit_per_column_and_side(tmp_path, monkeypatch, block_bytes):
    # printf("%6d, %6d, ..."): every number padded, the padding varying with its length (sample 0..999, a channel
    # first below 10000 after the rows judged): no one spacing was a habit and 7 rows in 10 were quarantined
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    rows = [(k, 30000 - 7 * k, 20000 + k % 7, 13000 + k % 9) for k in range(3000)]
    lines = ["sample,v_adc,i_adc,laser_adc"] + [", ".join(f"{x:6d}" for x in row) for row in rows]
    result, entry = ingest(write(tmp_path / "right", lines))
    assert entry["rows_kept"] == 3000 and not entry["reasons"]
    assert result.sample.tolist() == list(range(3000))
    # left-aligned ("%-6d") tick beside an Arduino ", " column of 5-digit numbers: the tick's trailing padding is
    # any, its leading side and the other columns keep their exact habit (a digit damaged into a space is seen)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k:<6d}, {10000 + k % 300}, {20000 + k % 400}, {13000 + k % 700}"
                                                for k in range(2000)]
    lines[1 + 23] = "23    , 10023, 20023, 1302 "
    lines[1 + 40] = "40    , 10040,  0040, 13040"
    lines[1 + 50] = " 50   , 10050, 20050, 13050"
    result, entry = ingest(write(tmp_path / "left", lines))
    assert [(r[0], r[3].split(" where")[0]) for r in result.quarantine] == [
        (25, "a space after laser_adc"), (42, "2 spaces before i_adc"), (52, "a space before sample")]
    assert entry["rows_kept"] == 1997


def test_a_crlf_file_converted_again_is_rejected_saying_so(tmp_path):
    # CR CR LF was said to be "CR only (classic Mac)"
    with pytest.raises(IngestError, match=r"line 1: lines end in CR CR LF \(a CRLF file converted again\?\)"):
        ingest(write_bytes(tmp_path, text(adc_lines(), "\r\r\n")))



def test_a_log_that_is_a_broken_link_is_the_projects_error(tmp_path):
    # ingest_file took the log's size before opening it: a bare FileNotFoundError (review rev14f N8)
    path = write(tmp_path, adc_lines())
    path.unlink()
    path.symlink_to(tmp_path / "gone.csv")
    with pytest.raises(IngestError, match="cannot open"):
        ingest(path)


def test_lf_cr_line_ends_are_rejected_saying_so_and_one_stray_cr_is_a_row(tmp_path):
    # Arduino's Serial.print("\n\r"): every row started with a CR and all were quarantined malformed, with a hint
    # that pointed elsewhere (review rev14f N2)
    with pytest.raises(IngestError, match=r"line 1: lines end in LF CR \(\\n\\r, e\.g\. Arduino"):
        ingest(write_bytes(tmp_path, text(adc_lines(), "\n\r")))
    lines = adc_lines()
    lines[1] = "\r" + lines[1]   # one damaged row is that row's, not the file's line ends
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_quarantined"] == 1 and entry["rows_kept"] == len(lines) - 2


@pytest.mark.parametrize("cut", ['"1017", "18284", ', '"'])
def test_a_header_in_another_order_on_the_line_of_a_row_cut_off_is_found(tmp_path, cut):
    # a quoted export joined on in another column order behind a row cut off (found by scripts/fuzz_ingest.py
    # --seed 11): only the first header's first name was looked for, so the rows after it were read with the first
    # header's mapping (v_adc as the tick: wrong values kept)
    first = ['"sample","v_adc","i_adc","laser_adc"'] + [f'"{k}","{10000 + k}","{20000 + k}","{13000 + k}"'
                                                        for k in range(30)]
    second = [f'"{10000 + k}","{k}","{20000 + k}","{13000 + k}"' for k in range(30)]
    result, entry = ingest(write(tmp_path, first + [cut + '"v_adc","sample","i_adc","laser_adc"'] + second))
    assert [r[1] for r in result.quarantine] == ["malformed_row"] and entry["rows_kept"] == 60
    assert result.sample[30:].tolist() == list(range(30))
    np.testing.assert_array_equal(result.v_V[30:], result.v_V[:30])


# ---------------------------------------------------------------- the review of issue 14 (round 6)

def test_a_habit_starting_after_the_rows_it_is_judged_on_is_said_once_for_the_file(tmp_path):
    # fixed-width columns whose padding starts after the first 1000 rows (a channel falling below 10000 counts
    # late in the run): half the rows were quarantined with no file-level warning
    lines = adc_lines(3000)
    lines[1501:] = [f"{k}, {9000 + k % 900},20000,13000" for k in range(1500, 3000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["reasons"] == {"malformed_row": 1500}
    warned(entry, "rows: malformed_row on 1500 of 3000 rows (first line 1502")


def test_a_daq_restarted_forward_without_a_header_is_said_once_for_the_file(tmp_path):
    # a DAQ restarted without a header, its time going on forward at another sub-ms grid offset: its second
    # recording was quarantined off_sampling_grid row by row, with no file-level warning
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000:.4f},5,50,0.1" for k in range(2000)]
    lines += [f"{5 + k / 1000 + 0.0004:.4f},5,50,0.1" for k in range(2000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["reasons"] == {"off_sampling_grid": 2000}
    warned(entry, "t_s: off_sampling_grid on 2000 of 4000 rows (first line 2002")


@pytest.mark.parametrize("first", ["0,10000,20000,13000", "0.000,5.0000,50.000,0.000"])
def test_a_log_without_a_header_is_told_so(tmp_path, first):
    # MATLAB's writematrix writes no header: the rejection listed the missing columns without saying why
    with pytest.raises(IngestError, match=r"line 1: missing column.*no header: the first line must name the columns"):
        ingest(write(tmp_path, [first, first]))


def test_an_unnamed_extra_column_is_named_in_the_warning(tmp_path):
    # pandas' to_csv writes its index as a first column with an empty name: the warning ended in ": "
    lines = ["," + adc_lines(20)[0]] + [f"{k},{line}" for k, line in enumerate(adc_lines(20)[1:])]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 20
    warned(entry, "ignored unknown column(s): (unnamed)")


# ---------------------------------------------------------------- spacing habits (review rev14f N1, R4, R5)

def _quarantined(result):
    return [(r[0], r[1], r[3].split(" where")[0]) for r in result.quarantine]


@pytest.mark.parametrize("block_bytes", [None, 64])
def test_a_digit_damaged_into_a_space_or_tab_where_the_habit_has_one_is_quarantined(tmp_path, monkeypatch, block_bytes):
    # Arduino's Serial.print(", "): one space before each number but the first. A last digit damaged into a space
    # (1302 ) or a first one (two spaces where the habit is one) was stripped like the habit's and kept 10x off
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    lines = [", ".join(line.split(",")) for line in adc_lines()]
    lines[1 + 23] = "23, 10023, 20023, 1302 "
    lines[1 + 30] = "30, 1003 , 20030, 13030"
    lines[1 + 40] = "40, 10040,  0040, 13040"
    lines[1 + 45] = "45, 10045,520045, 13045"  # a space damaged into a digit (it passed for fixed-width columns)
    result, entry = ingest(write(tmp_path / "spaces", lines))
    assert _quarantined(result) == [(25, "malformed_row", "a space after laser_adc"),
                                    (32, "malformed_row", "a space after v_adc"),
                                    (42, "malformed_row", "2 spaces before i_adc"),
                                    (47, "malformed_row", "no space before i_adc")]
    assert entry["rows_kept"] == N - 4
    # a tab after each delimiter: a tab more is damage too
    lines = [",\t".join(line.split(",")) for line in adc_lines()]
    lines[1 + 30] = "30,\t10030,\t20030,\t\t3030"
    result, entry = ingest(write(tmp_path / "tabs", lines))
    assert _quarantined(result) == [(32, "malformed_row", "2 tabs before laser_adc")] and entry["rows_kept"] == N - 1


def test_a_habit_needs_two_lines_showing_it(tmp_path):
    # one damaged row of a short recording was "the habit" (a quarter of its rows): kept as 3003 counts; a one-row
    # log whose row had a tab was kept. The header is one of the lines judged: a one-row Arduino log keeps its row
    short = adc_lines(4)
    short[4] = "3,10003,20003, 3003"
    one_row = adc_lines(1)
    one_row[1] = "\t" + one_row[1]
    for name, lines in (("short", short), ("one_row", one_row)):
        result, entry = ingest(write(tmp_path / name, lines))
        assert [r[1] for r in result.quarantine] == ["malformed_row"] and entry["rows_kept"] == len(lines) - 2
    result, entry = ingest(write(tmp_path / "arduino", [", ".join(line.split(",")) for line in adc_lines(1)]))
    assert entry["rows_kept"] == 1 and result.quarantine == []


def test_a_header_ending_in_a_delimiter_is_no_habit_where_the_rows_show_none(tmp_path):
    # the header counted as the habit on its own: a last digit damaged into the delimiter was kept as 1302 counts
    lines = adc_lines()
    lines[0] += ","
    lines[1 + 20] = "20,10020,20020,1302,"
    result, entry = ingest(write(tmp_path, lines))
    assert _quarantined(result) == [(22, "malformed_row", "a trailing delimiter")] and entry["rows_kept"] == N - 1


@pytest.mark.parametrize("shown, habit", [(10, True), (9, False)])
def test_a_habit_is_shown_by_a_quarter_of_the_lines_judged(tmp_path, shown, habit):
    # HABIT_SHARE: of the header and 39 rows (40 lines), 10 rows with a trailing delimiter are the habit, 9 are not
    lines = adc_lines(39)
    for k in range(1, 1 + shown):
        lines[4 * k - 2] += ","
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == (39 if habit else 39 - shown)


@pytest.mark.parametrize("bad, said", [(10, True), (9, False)])
def test_a_reason_on_a_quarter_of_the_rows_is_said_for_the_file(tmp_path, bad, said):
    # COMMON_SHARE: 10 of 40 rows with negative counts are a quarter (the file-level warning), 9 are not
    lines = adc_lines(40)
    for k in range(bad):
        lines[1 + 4 * k] = f"{4 * k},-1000,{20000 + 4 * k},{13000 + 4 * k}"
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 40 - bad
    assert any(w.startswith(f"v_adc: adc_out_of_range on {bad} of 40 rows") for w in entry["warnings"]) == said


def test_a_file_joined_with_itself_is_said_at_its_first_row_whatever_the_read_blocks(tmp_path, monkeypatch):
    # where a read block ended at the repeated header the warning named line 0 (review rev14f R3)
    rows = [f"{k},{10000 + 7 * k % 300},{20000 + 11 * k % 500},{13000 + 13 * k % 700}" for k in range(N)]
    lines = ["sample,v_adc,i_adc,laser_adc", *rows]
    monkeypatch.setattr(reader, "BLOCK_BYTES", len(text(lines[1:] + lines[:1])))  # a block ends at the header
    result, entry = ingest(write(tmp_path, lines + lines))
    warned(entry, f"the recording from line {N + 3} (after a repeated header) begins with the same rows")


def test_a_short_recording_that_is_the_one_before_again_is_said(tmp_path):
    # a one-row export joined on twice: the row kept twice without a word (too few rows to show values that vary;
    # fuzz seed 14)
    lines = ["sample,v_adc,i_adc,laser_adc", "0,55744,41743,33497"]
    result, entry = ingest(write(tmp_path, lines + lines + [lines[0], "0,31010,33542,49489"]))
    assert entry["rows_kept"] == 3
    warned(entry, "the recording from line 4 (after a repeated header) begins with the same rows")
    assert sum("joined on twice" in w for w in entry["warnings"]) == 1


def test_a_wild_first_stamp_of_a_drifting_clock_costs_its_own_row(tmp_path):
    # 0.001 s damaged into 10000 s made every later stamp "a fall back near 0" (a DAQ restart): the clock was fitted
    # on that one stamp, without its rate, and the last third of a -150 ppm log went off the grid (fuzz seed 16)
    lines = drifting_lines(-150, rows=2001, start_s=0.001, offset_samples=0.0)
    lines[1] = "10000.0000000," + lines[1].split(",", 1)[1]
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(2, "tick_jump")] and entry["rows_kept"] == 2000
    assert entry["clock"]["rate_followed"]


# ---------------------------------------------------------------- fixed-width columns (review rev14h)

def _arduino_rows(n, delimiter=", "):
    return ["sample,v_adc,i_adc,laser_adc"] + [delimiter.join(str(x) for x in (k, 10000 + k % 300, 21000 + k % 300,
                                                                                13000 + k % 700)) for k in range(n)]


@pytest.mark.parametrize("delimiter, damaged", [
    (", ", lambda k: f"{k}, {10000 + k % 300},  1{k % 300:03d}, {13000 + k % 700}"),  # 21100 -> "  1100"
    (", ", lambda k: f"{k}, {10000 + k % 300},  0{k % 300:03d}, {13000 + k % 700}"),  # 20100 -> "  0100"
    (", ", lambda k: f"{k}, {10000 + k % 300}, {21000 + k % 300}, {(13000 + k % 700) // 10} "),  # last digit
    (",", lambda k: f"{k},{10000 + k % 300},{21000 + k % 300},{(13000 + k % 700) // 10} ")])
def test_the_same_digit_damaged_into_a_space_twice_in_the_judged_rows_is_no_fixed_width_column(tmp_path, delimiter,
                                                                                               damaged):
    # Arduino's ", ": two rows among the first 1000 with the same edge digit of one column damaged into a space
    # (", 20000" -> ",  0000", the same width) made the column "fixed-width", and every such row was kept 10x off
    # (review rev14h H1): damage is one row's jump, and printf never pads a number with a leading zero
    lines = _arduino_rows(1500, delimiter)
    for k in (100, 700, 1200):
        lines[1 + k] = damaged(k)
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [102, 702, 1202] and entry["rows_kept"] == 1497


def test_two_rows_side_by_side_damaged_alike_are_no_fixed_width_column(tmp_path):
    # 21100 and 21101 with their first digit damaged into a space on two rows in a row: each is near the other's
    # value, but a number's padding changes where its length does, beside a row of the other padding
    lines = _arduino_rows(1500)
    for k in (100, 101, 1200):
        lines[1 + k] = f"{k}, {10000 + k % 300},  1{k % 300:03d}, {13000 + k % 700}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [102, 103, 1202] and entry["rows_kept"] == 1497


@pytest.mark.parametrize("row", [
    lambda k: f"{9000 + k:8d},{10000 + k % 300},{20000 + k % 400},{13000 + k % 700}",     # %8lu tick from 9000
    lambda k: f"{999000 + k:8d}, {10000 + k % 300}, {20000 + k % 400}, {13000 + k % 700}",  # millis() crossing 1e6
    lambda k: ",".join(f"{x:6d}" for x in (9000 + k, 9000 + k, 20000 + k % 400, 13000 + k % 700)),
    lambda k: ", ".join(f"{x:6d}" for x in (k, 11000 - k, 20000 + k % 400, 13000 + k % 700))])
def test_fixed_width_columns_widening_or_narrowing_after_the_judged_rows_are_kept(tmp_path, row):
    # printf columns of one width whose numbers all had one length over the first 1000 rows (a tick from 9000,
    # millis() near 10**6, a channel first below 10000 later): every row after the change was quarantined
    # (review rev14h H3)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [row(k) for k in range(1500)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 1500 and not entry["reasons"]
    assert np.all(np.diff(result.sample) == 1) and result.v_V.min() > 0


def test_an_ignored_text_column_is_no_evidence_of_the_separator_of_fixed_width_ones(tmp_path):
    # printf("%6d, %6d, %6d, %6d,%s"): the unpadded note is its own text, not the ", " separator's absence
    lines = ["sample,v_adc,i_adc,laser_adc,note"] + [
        ", ".join(f"{x:6d}" for x in (k, 11000 - k, 20000 + k % 400, 13000 + k % 700)) + ",ok" for k in range(1500)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 1500 and not entry["reasons"]


def test_a_padded_column_of_another_width_keeps_its_exact_habit_beside_a_fixed_width_one(tmp_path):
    # printf("%6d,  %d,%d,%d"): the two spaces before v_adc never vary and its width is not the tick's; it was
    # taken as fixed-width for sitting beside one, and 10000 with its first digit damaged ("   0000") kept as 0
    # counts (review rev14h M1)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k:6d},  {10000 + k % 300},{20000 + k % 400},{13000 + k % 700}"
                                                for k in range(1500)]
    for k in (1100, 1300):
        lines[1 + k] = f"{k:6d},   {k % 300:04d},{20000 + k % 400},{13000 + k % 700}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [1102, 1302] and entry["rows_kept"] == 1498


def test_a_column_without_a_width_habit_is_no_fixed_width_column(tmp_path):
    # numbers of many lengths (", %d", no width a quarter of the rows): a first digit damaged into a space on two
    # rows that are near their neighbours' values is no format's padding without a width the column keeps
    values = [23456, 7, 42, 123, 4567, 23457, 8, 43, 124]
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k}, {values[k % 9]}, {20000 + k % 400}, {13000 + k % 700}"
                                                for k in range(1200)]
    for k in (104, 203, 1103):  # 23457 -> " 3457", beside 4567
        lines[1 + k] = f"{k},  3457, {20000 + k % 400}, {13000 + k % 700}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [106, 205, 1105] and entry["rows_kept"] == 1197


def test_quoted_thousands_separators_are_told_as_such(tmp_path):
    # an en-US export's "10,000","20,000" was rejected as a decimal comma with the hint to use '.' as the decimal
    # mark (review rev14h L1); a decimal-comma export keeps its hint (test above)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f'{k},"{10 + k % 50},{k % 1000:03d}","20,000","13,{k % 1000:03d}"'
                                                for k in range(N)]
    with pytest.raises(IngestError, match=r'line 2: numbers with thousands separators in quotes \("10,000"\)'):
        ingest(write(tmp_path, lines))


def test_quoted_decimal_comma_numbers_on_a_few_of_the_first_lines_are_those_rows_damage(tmp_path):
    # fewer than half of the first 20 data lines with a quoted "1,5" in a read column: no export habit, the rows
    # are quarantined as non-numeric and the file read
    lines = adc_lines()
    for k in (2, 5, 9):
        lines[1 + k] = f'{k},"1,5",{20000 + k},{13000 + k}'
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [4, 7, 11] and entry["rows_kept"] == N - 3


@pytest.mark.parametrize("block_bytes", [None, 64])
def test_a_padded_number_with_a_leading_zero_in_a_fixed_width_column_is_damage(tmp_path, monkeypatch, block_bytes):
    # printf("%6d, %6d,..."): 20100 with its first digit damaged into a space ("  0100") has the column's width and
    # any padding is its habit, so it was kept as 100 counts; printf's space padding never writes a leading zero
    monkeypatch.setattr(reader, "BLOCK_BYTES", block_bytes or reader.BLOCK_BYTES)
    # (", ": "%6d,%6d" of 5-digit channels writes what "%6d, %d" does, so those keep their exact habit)
    rows = [(k, 10000 + k % 300, 20000 + k % 400, 13000 + k % 700) for k in range(1200)]
    lines = ["sample,v_adc,i_adc,laser_adc"] + [", ".join(f"{x:6d}" for x in row) for row in rows]
    for k in (300, 1100):
        lines[1 + k] = lines[1 + k].replace(f", {20000 + k % 400:6d},", f",    0{k % 400:03d},")
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(302, "malformed_row"), (1102, "malformed_row")]
    assert "a leading zero in i_adc" in result.quarantine[0][3] and entry["rows_kept"] == 1198
    assert result.sample.tolist()[:3] == [0, 1, 2]  # "     0": a zero alone is a number printf pads


# ---------------------------------------------------------------- fixed-width columns (review rev14i)

@pytest.mark.parametrize("tick, base", [("{:6d}", 10000), ("{:5d}", 1000)])  # a 16-bit and a 12-bit ADC
def test_the_separators_space_is_no_padding_of_a_fixed_width_tick_s_width(tmp_path, tick, base):
    # sprintf("%6lu, %u, ..."): an Arduino ", " channel of 5 digits beside a tick 6 wide is 6 wide with its
    # separator's space; it was taken as the tick's width habit, and 21200 damaged into "  1200" was kept as 1200
    # counts (review rev14i H1). "%6lu,%6u" writes the same text: the column keeps its exact habit
    def row(k, i_adc):
        return f"{tick.format(k)}, {base + k % 300}, {i_adc}, {base + 300 + k % 700}"
    lines = ["sample,v_adc,i_adc,laser_adc"] + [row(k, 2 * base + base // 10 + k % 300) for k in range(1500)]
    for k in (500, 1200):  # 21000 + ... (2100 + ...) with its first digit damaged
        lines[1 + k] = row(k, " " + str(2 * base + base // 10 + k % 300)[1:])
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [502, 1202] and entry["rows_kept"] == 1498


@pytest.mark.parametrize("row", [
    lambda k: f"{k / 1000:.3f},{4 + k % 5 * 0.01:8.3f},{5 + k * 0.00625:8.3f},{5 + k % 7 * 0.01:8.3f}",  # MATLAB
    lambda k: f"{k / 1000:.3f}, {4 + k % 5 * 0.01:8.3f}, {5 + k * 0.00625:8.3f}, {5 + k % 7 * 0.01:8.3f}",  # dtostrf
    lambda k: f"{k},{9150 + k:6d},{20000 + k % 400:6d},{13000 + k % 700:6d}"])  # printf("%d,%6d,...")
def test_a_fixed_width_column_crossing_a_decade_once_in_the_judged_rows_is_kept(tmp_path, row):
    # a ramp crossing 10 (or 10000) once, at row 800: one padding change, which persists, was no evidence of a
    # format (two were needed), and the 3200 rows from it on were quarantined (review rev14i H2)
    lines = ["t_s,v_V,i_mA,laser_mm" if "." in row(0) else "sample,v_adc,i_adc,laser_adc"] + [
        row(k) for k in range(4000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 4000 and not entry["reasons"]


@pytest.mark.parametrize("separator", [",", ", "])
def test_a_fixed_width_column_crossing_zero_is_kept(tmp_path, separator):
    # "%8.3f" around 0 (a laser 0.27 + 0.3 sin, under 0 on 14 % of the rows): -0.123 beside 0.087 is no factor of
    # 2 apart, so the sign's padding change showed no format and every negative excursion was quarantined
    # (review rev14i H3)
    def row(k):
        laser = 0.27 + 0.3 * math.sin(2 * math.pi * k / 500)
        return f"{k / 1000:.3f}{separator}{5 + k % 3 * 0.01:8.3f}{separator}{50 + k % 7:8.3f}{separator}{laser:8.3f}"
    lines = ["t_s,v_V,i_mA,laser_mm"] + [row(k) for k in range(3000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 3000 and not entry["reasons"] and np.ptp(result.d_mm) > 0.59  # the whole swing


def test_a_first_digit_damaged_just_below_a_decade_is_no_format(tmp_path):
    # a channel at 1999x: 19999 with its first digit damaged ("  9999") is within a factor of 2 of a neighbour
    # (19992); twice in the judged rows it made the column "fixed-width" and every such damage was kept at half
    # the value (review rev14i H4)
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k}, {10000 + k % 300}, {19990 + k % 10}, {13000 + k % 700}"
                                                for k in range(3000)]
    for k in (109, 709, 1509, 2509):
        lines[1 + k] = f"{k}, {10000 + k % 300},  9999, {13000 + k % 700}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [111, 711, 1511, 2511] and entry["rows_kept"] == 2996


@pytest.mark.parametrize("separator", [",", ", "])  # a plain DAQ export; Serial.print(x, 3) with ", "
@pytest.mark.parametrize("column, damage", [
    (2, lambda text: text[:-1] + " "),  # i_mA's last digit: 52.394 -> "52.39 " (0.004 off)
    (1, lambda text: " " + text[1:]),   # v_V's first digit, of a one-digit integer part: 3.499 -> " .499"
])
def test_one_damaged_row_in_the_judged_rows_makes_no_column_fixed_width(tmp_path, separator, column, damage):
    # one row damaged changes the padding twice, into the damage and back; the change back "persisted" on the
    # next row, so a single damaged row made the column fixed-width and every such damage was kept, in files
    # with no padding at all (review rev14j H1)
    def fields(k):
        return [f"{k / 1000:.3f}", f"{3.1 + k % 400 * 0.001:.3f}", f"{52.1 + k % 300 * 0.001:.3f}",
                f"{0.3 + k % 500 * 0.001:.3f}"]
    lines = ["t_s,v_V,i_mA,laser_mm"] + [separator.join(fields(k)) for k in range(3000)]
    for k in (300, 2500):  # one in the judged rows, one after
        damaged = fields(k)
        damaged[column] = damage(damaged[column])
        lines[1 + k] = separator.join(damaged)
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [302, 2502] and entry["rows_kept"] == 2998


@pytest.mark.parametrize("special", ["     NaN", "     nan", "    -Inf"])
def test_a_nan_or_an_infinity_in_a_fixed_width_column_is_a_row_s_fault_not_a_traceback(tmp_path, special):
    # MATLAB fprintf('%8.3f', NaN) writes "     NaN", numpy savetxt "     nan": the crossing check took the
    # number's digits with int(), which raises on NaN and infinity (review rev14j H2)
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 1000:.3f},{5 + k * 0.00625:8.3f},{50 + k % 7:8.3f},{0.5:8.3f}"
                                         for k in range(3000)]
    lines[1 + 300] = f"{0.3:.3f},{special},{50:8.3f},{0.5:8.3f}"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[0] for r in result.quarantine] == [302] and entry["rows_kept"] == 2999


def test_a_padded_column_shows_the_width_habit_of_any_fixed_width_column(tmp_path):
    # printf("%d,%6d,%6d,%6d"): v_adc crosses 10000 in the judged rows (a format), i_adc is padded beyond the
    # separator to the same width and crosses later; the tick is unpadded: rule (c) with a reference column
    # that is not the line's first
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k},{9500 + k:6d},{9000 + k % 7 + k // 2:6d},{13000 + k % 700:6d}"
                                                for k in range(3000)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 3000 and not entry["reasons"]


def test_a_quoted_comma_number_with_a_leading_zero_is_a_decimal_comma(tmp_path):
    # "0,500" is no number written with a thousands separator (that has no leading zero): a decimal comma
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f'{k},"0,{k % 1000:03d}","20,000","13,{k % 1000:03d}"'
                                                for k in range(N)]
    with pytest.raises(IngestError, match=r'line 2: numbers with a decimal comma in quotes \("0,000"\)'):
        ingest(write(tmp_path, lines))

