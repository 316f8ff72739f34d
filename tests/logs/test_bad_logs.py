"""A corpus of bad logs: each gives a specific message naming file, line and field, or a documented
repair, and the row accounting (rows in = kept + quarantined) always holds."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import yaml

from smasense.logs.errors import IngestError

from logfiles import CARD, N, adc_lines, ingest, only_quarantined, physical_lines, write  # noqa: E402


def test_clean_log_keeps_every_row(tmp_path):
    result, entry = ingest(write(tmp_path, adc_lines()))
    assert entry["rows_in"] == entry["rows_kept"] == N and entry["warnings"] == []
    assert result.v_V[0] == pytest.approx(10000 * 3.0 / 65535 * 5.0)
    assert result.d_mm[0] == pytest.approx(13000 * 3.0 / 65535 * 3.33333 - 2.0)


def test_truncated_last_line(tmp_path):
    lines = adc_lines()
    lines[-1] = lines[-1].rsplit(",", 2)[0]  # "49,10049"
    result, entry = ingest(write(tmp_path, lines))
    line, reason, field, value = only_quarantined(result)
    assert (line, reason) == (N + 1, "malformed_row") and "2 fields where the header has 4" in value
    assert entry["rows_in"] == N and entry["rows_kept"] == N - 1


def test_non_numeric_field(tmp_path):
    lines = adc_lines()
    lines[10] = "9,abc,20009,13009"
    result, _ = ingest(write(tmp_path, lines))
    assert only_quarantined(result) == (11, "non_numeric", "v_adc", "abc")


def test_nan_and_empty_fields(tmp_path):
    lines = adc_lines()
    lines[5] = "4,NaN,20004,13004"
    lines[6] = "5,10005,,13005"
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:3] for r in result.quarantine] == [(6, "missing_value", "v_adc"), (7, "missing_value", "i_adc")]
    assert entry["reasons"] == {"missing_value": 2}


def test_missing_column_fails_naming_it(tmp_path):
    lines = [",".join(l.split(",")[:3]) for l in adc_lines()]
    with pytest.raises(IngestError, match=r"run.csv, line 1: missing column\(s\) laser_adc") as exc:
        ingest(write(tmp_path, lines))
    assert exc.value.field == "laser_adc"


def test_unknown_extra_column_is_ignored_with_a_warning(tmp_path):
    lines = [l + (",temp_C" if k == 0 else ",23.1") for k, l in enumerate(adc_lines())]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == N and entry["warnings"] == ["ignored unknown column(s): temp_C"]


def test_two_rows_of_one_tick_that_cannot_be_told_apart_are_both_quarantined(tmp_path):
    lines = adc_lines()
    lines.insert(12, "10,11111,20010,13010")  # second row for tick 10, other values: which one is tick 10?
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:3] for r in result.quarantine] == [(12, "duplicate_tick", "sample"), (13, "duplicate_tick", "sample")]
    assert entry["rows_in"] == N + 1 and entry["rows_kept"] == N - 1 and entry["gaps"]["missing_ticks"] == 1
    # the same line twice: one is kept
    lines[12] = lines[11]
    result, entry = ingest(write(tmp_path / "same", lines))
    assert only_quarantined(result)[:3] == (13, "duplicate_tick", "sample") and entry["rows_kept"] == N


def test_out_of_order_ticks(tmp_path):
    lines = adc_lines()
    lines[21], lines[22] = lines[22], lines[21]  # ticks ..., 19, 21, 20, 22 ...
    result, _ = ingest(write(tmp_path, lines))
    assert only_quarantined(result)[:3] == (23, "tick_out_of_order", "sample")


def test_gaps_split_into_segments_without_losing_rows(tmp_path):
    lines = adc_lines()
    del lines[31:36]  # ticks 30..34 missing
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_quarantined"] == 0 and entry["gaps"] == {"count": 1, "missing_ticks": 5, "largest_ticks": 5}
    assert list(np.unique(result.segment)) == [0, 1] and result.segment[29] == 0 and result.segment[30] == 1
    assert "1 gap(s), 5 missing ticks: split into 2 segments" in entry["warnings"]


def test_adc_saturation_and_range(tmp_path):
    lines = adc_lines()
    lines[3] = "2,65535,20002,13002"   # voltage channel at full scale
    lines[4] = "3,10003,20003,0"       # laser at zero: beam out of range
    lines[5] = "4,10004,70000,13004"   # beyond a 16-bit converter
    lines[6] = "5,10005,-3,13005"      # negative current counts
    lines[7] = "6,10006.5,20006,13006"  # fractional count
    result, _ = ingest(write(tmp_path, lines))
    assert [r[:3] for r in result.quarantine] == [
        (4, "adc_saturated", "v_adc"), (5, "adc_saturated", "laser_adc"), (6, "adc_out_of_range", "i_adc"),
        (7, "adc_out_of_range", "i_adc"), (8, "non_integer", "v_adc")]


def test_zero_current_is_kept_for_the_low_current_policy(tmp_path):
    lines = adc_lines()
    lines[8] = "7,0,0,13007"
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_quarantined"] == 0 and result.i_mA[7] == 0.0


@pytest.mark.parametrize("content, message", [
    ("", r"run.csv, line 1: empty file \(0 bytes\)"),
    ("sample,v_adc,i_adc,laser_adc", r"run.csv, line 1: header only: no data rows"),
    ("t_s,v_V,i_mA,laser_mm", r"run.csv, line 1: header only: no data rows"),  # found by scripts/fuzz_ingest.py
])
def test_empty_and_header_only_files(tmp_path, content, message):
    path = tmp_path / "raw" / "type1" / "run.csv"
    write(tmp_path, adc_lines())
    path.write_text(content + ("\n" if content else ""))
    with pytest.raises(IngestError, match=message):
        ingest(path)


def test_missing_run_card(tmp_path):
    with pytest.raises(IngestError, match=r"run.csv: missing run card run.run.yaml"):
        ingest(write(tmp_path, adc_lines(), card=None))


@pytest.mark.parametrize("change, message, field", [
    ({"sample_rate_Hz": 500.0}, r"run card sample_rate_Hz = 500, but the pipeline works at 1000 Hz", "sample_rate_Hz"),
    ({"wire": "type7"}, r"run card wire 'type7' is not a known wire type", "wire"),
    ({"wire": "type2"}, r"run card wire 'type2' does not match its folder data/raw/type1/", "wire"),
    ({"split": "holdout"}, r"run card split 'holdout' must be one of train, val, test", "split"),
    ({"adc": {"bits": 16}}, r"run card is missing 'adc.reference_V'", "adc.reference_V"),
    ({"wire": ["type1"]}, r"run card wire \['type1'\] is not a known wire type", "wire"),  # was a TypeError
    # the run id names the output files: one with a path in it wrote outside data/interim/<wire>/
    ({"run_id": "../../escaped"}, r"run card run_id '../../escaped' must be a plain file name", "run_id"),
    ({"run_id": 42}, r"run card run_id 42 must be a plain file name .*quote a number", "run_id"),
    ({"run_id": ""}, r"run card run_id '' must be a plain file name", "run_id"),
    # its counts were converted to inf (i_mA: 66.7 x 1e308) and kept
    ({"adc": {"bits": 16, "reference_V": 1e308}}, r"reference_V = 1e\+308 with calibration.v.gain_per_V = 5 .*"
                                                   "overflows", "adc.reference_V"),
])
def test_run_card_inconsistent_with_data_or_pipeline(tmp_path, change, message, field):
    with pytest.raises(IngestError, match=message) as exc:
        ingest(write(tmp_path, adc_lines(), card={**CARD, **change}))
    assert exc.value.field == field and exc.value.path.endswith("run.run.yaml")


def test_run_card_integral_float_bits_is_that_integer(tmp_path):
    # `bits: 16.0` passed the card check, then a TypeError (1 << 16.0) escaped the conversion
    result, entry = ingest(write(tmp_path, adc_lines(), card={**CARD, "adc": {"bits": 16.0, "reference_V": 3.0}}))
    assert entry["rows_kept"] == N and result.v_V[0] == pytest.approx(10000 * 3.0 / 65535 * 5.0)
    with pytest.raises(IngestError, match=r"adc.bits must be an integer in 8..24, got 16.5") as exc:
        ingest(write(tmp_path / "half", adc_lines(), card={**CARD, "adc": {"bits": 16.5, "reference_V": 3.0}}))
    assert exc.value.field == "adc.bits"


def test_run_card_with_a_date_is_ingested_with_the_date_as_text(tmp_path):
    """``date: 2026-12-13`` (YAML reads a date) escaped as a TypeError from the interim file's JSON metadata."""
    from smasense.logs.ingest import ingest_to_files, read_interim
    from logfiles import SETTINGS
    path = write(tmp_path, adc_lines(), card=None)
    (path.parent / "run.run.yaml").write_text(yaml.safe_dump(CARD) + "date: 2026-12-13\nstarted: 2026-12-13 10:00:00\n")
    entry = ingest_to_files(path, "type1", SETTINGS, tmp_path / "interim")
    assert entry["rows_kept"] == N
    _, card = read_interim(tmp_path / "interim" / "type1" / "run.parquet")
    assert card["date"] == "2026-12-13" and card["started"] == "2026-12-13T10:00:00"


@pytest.mark.parametrize("extra, message, field", [
    ("1: one", r"run card key 1 must be text \(quote it\)", "1"),
    ("blob: !!binary aGVsbG8=", r"run card field 'blob' holds a bytes", "blob"),
    ("tags: !!set {a, b}", r"run card field 'tags' holds a set", "tags"),
    ("x: " + "[" * 50000 + "]" * 50000, r"run card of \d+ bytes: at most 65536", None),  # libyaml crashed (stack)
    ("x: " + "[" * 1000 + "]" * 1000, r"run card nests '\[' or '\{' over 16 deep", None),  # RecursionError in JSON
    # aliases: nine levels of nine references stand for 9^9 values (the JSON of the metadata never ended)
    ("a0: &a0 [1]\n" + "".join(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 9)}]\n" for k in range(1, 10)),
     r"run card too large or nested too deep", "a4[5][2][7][5][0]"),
])
def test_run_card_that_json_cannot_hold_fails_naming_the_field(tmp_path, extra, message, field):
    from smasense.logs.ingest import ingest_to_files
    from logfiles import SETTINGS
    path = write(tmp_path, adc_lines(), card=None)
    (path.parent / "run.run.yaml").write_text(yaml.safe_dump(CARD) + extra + "\n")
    with pytest.raises(IngestError, match=r"run.run.yaml(, line \d+)?: " + message) as err:
        ingest_to_files(path, "type1", SETTINGS, tmp_path / "interim")
    assert err.value.field == field


def test_run_card_not_utf8_or_unreadable_fails_naming_it(tmp_path):
    # these escaped as UnicodeDecodeError and IsADirectoryError
    path = write(tmp_path / "latin1", adc_lines())
    card_file = path.with_name("run.run.yaml")
    card_file.write_bytes(card_file.read_bytes().replace(b"split: train", b"split: train # \xe9t\xe9"))
    with pytest.raises(IngestError, match=r"run.run.yaml, line \d+: run card is not UTF-8 text \(byte 0xe9"):
        ingest(path)
    path = write(tmp_path / "folder", adc_lines(), card=None)
    path.with_name("run.run.yaml").mkdir()
    with pytest.raises(IngestError, match=r"run.run.yaml: cannot read the run card: Is a directory"):
        ingest(path)


def test_physical_unit_file(tmp_path):
    result, entry = ingest(write(tmp_path, physical_lines()))
    assert entry["variant"] == "physical" and entry["rows_kept"] == N
    np.testing.assert_array_equal(result.sample, np.arange(N))
    assert result.d_mm[10] == pytest.approx(1.0)


def test_physical_unit_values_out_of_range_and_negative_current(tmp_path):
    lines = physical_lines()
    lines[3] = "0.002,99.0,50.02,0.2"    # 99 V across a wire
    lines[4] = "0.003,5.003,-5.0,0.3"    # negative current
    lines[5] = "0.004,5.004,50.04,42.0"  # beyond the laser's range
    result, _ = ingest(write(tmp_path, lines))
    assert [r[:3] for r in result.quarantine] == [(4, "out_of_physical_range", "v_V"),
                                                  (5, "out_of_physical_range", "i_mA"),
                                                  (6, "out_of_physical_range", "laser_mm")]


def test_physical_unit_time_step_inconsistent_with_run_card(tmp_path):
    lines = ["t_s,v_V,i_mA,laser_mm"] + [f"{k / 500:.4f},5,50,0.1" for k in range(N)]  # a 500 Hz log
    with pytest.raises(IngestError, match=r"time stamps are 0.002 s apart but the run card says sample_rate_Hz = 1000"):
        ingest(write(tmp_path, lines))


def test_parquet_log_equals_csv_log(tmp_path):
    csv_result, _ = ingest(write(tmp_path, adc_lines()))
    data = np.array([[int(x) for x in l.split(",")] for l in adc_lines()[1:]])
    table = pa.table({c: data[:, k] for k, c in enumerate(("sample", "v_adc", "i_adc", "laser_adc"))})
    pq.write_table(table, tmp_path / "raw" / "type1" / "run2.parquet")
    (tmp_path / "raw" / "type1" / "run2.run.yaml").write_text(yaml.safe_dump(CARD))
    pq_result, entry = ingest(tmp_path / "raw" / "type1" / "run2.parquet")
    np.testing.assert_array_equal(pq_result.v_V, csv_result.v_V)
    np.testing.assert_array_equal(pq_result.sample, csv_result.sample)


def test_parquet_with_text_column_names_the_row(tmp_path):
    table = pa.table({"sample": [0, 1, 2], "v_adc": ["10", "x", "12"], "i_adc": [1, 2, 3], "laser_adc": [5, 6, 7]})
    path = tmp_path / "raw" / "type1" / "run.parquet"
    path.parent.mkdir(parents=True)
    pq.write_table(table, path)
    (path.parent / "run.run.yaml").write_text(yaml.safe_dump(CARD))
    result, _ = ingest(path)
    assert only_quarantined(result) == (2, "non_numeric", "v_adc", "x")


def _parquet_log(tmp_path, columns: dict):
    path = tmp_path / "raw" / "type1" / "run.parquet"
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table(columns), path)
    (path.parent / "run.run.yaml").write_text(yaml.safe_dump(CARD))
    return path


def test_parquet_with_a_column_name_not_utf8_fails_naming_the_file(tmp_path):
    n = 5
    path = _parquet_log(tmp_path, {c: np.arange(n) for c in ("sample", "v_adc", "i_adc", "laser_adc")})
    path.write_bytes(path.read_bytes().replace(b"laser_adc", b"laser_\xffdc"))  # a flipped byte in the footer
    with pytest.raises(IngestError, match="not a readable Parquet file") as info:
        ingest(path)
    assert "run.parquet" in str(info.value)


def test_parquet_tick_beyond_float_range_quarantines_its_row_only(tmp_path):
    sample = np.arange(N, dtype=np.int64)
    sample[20] = 2 ** 60 + 1
    path = _parquet_log(tmp_path, {"sample": sample, "v_adc": np.arange(10000, 10000 + N),
                                   "i_adc": np.arange(20000, 20000 + N), "laser_adc": np.arange(13000, 13000 + N)})
    result, entry = ingest(path)
    line, reason, field, _ = only_quarantined(result)
    assert (line, reason, field) == (21, "tick_out_of_range", "sample")
    assert entry["rows_kept"] == N - 1


def test_a_data_row_behind_a_comment_mark_is_quarantined_not_skipped(tmp_path):
    lines = adc_lines()
    lines.insert(1, "# logger 2, 10, 20, 30")  # a comment, even with the header's field count
    lines[21] = "#" + lines[21][1:]  # row 19's first byte damaged into '#'
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_in"] == N
    line, reason, _, why = only_quarantined(result)
    assert (line, reason) == (22, "malformed_row") and "behind '#'" in why


@pytest.mark.parametrize("step", [2, 1000])
def test_an_adc_counter_that_skips_ticks_between_most_rows_is_rejected_naming_sample(tmp_path, step):
    # a logger writing every second sample, or microseconds as the tick: every row was kept as its own segment
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k * step},{10000 + k},{20000 + k},{13000 + k}" for k in range(N)]
    with pytest.raises(IngestError, match=r"line 1: sample: the counter skips ticks between most rows \(49 gaps") as err:
        ingest(write(tmp_path, lines))
    assert err.value.field == "sample"
    # every second row bad (quarantined): the ticks it leaves out are its own rows' (kept, one segment a row)
    lines = adc_lines()
    lines[2::2] = [line.replace(",", ";", 1) for line in lines[2::2]]
    result, entry = ingest(write(tmp_path / "bad_rows", lines))
    assert entry["rows_kept"] == N // 2 and entry["gaps"]["count"] == N // 2 - 1


def test_a_reason_on_most_rows_is_said_for_the_file_with_what_to_check(tmp_path):
    # a signed (bipolar) ADC's negative counts quarantined every row with no word for the file of why
    lines = ["sample,v_adc,i_adc,laser_adc"] + [f"{k},{-1000 - k},{20000 + k},{13000 + k}" for k in range(N)]
    result, entry = ingest(write(tmp_path, lines))
    assert entry["rows_kept"] == 0 and entry["reasons"] == {"adc_out_of_range": N}
    assert any(w.startswith(f"v_adc: adc_out_of_range on {N} of {N} rows (first line 2: '-1000'): counts must lie in "
                            "0..2^bits - 1: check the run card's adc.bits") for w in entry["warnings"]), entry["warnings"]


@pytest.mark.parametrize("delimiter, damaged, mark", [(",", "12,10012,20012,1301.", "."),
                                                     ("\t", "12\t10012\t20012\t1301,", ",")])
def test_an_adc_count_ending_in_a_bare_decimal_mark_is_quarantined(tmp_path, delimiter, damaged, mark):
    # a last digit damaged into '.' (',' in a tab file with a decimal comma) was kept as 1301 counts; 10029.000 (a
    # float-formatted count) is still read
    lines = [line.replace(",", delimiter) for line in adc_lines()]
    lines[13] = damaged
    lines[30] = delimiter.join(["29", f"10029{mark}000", f"20029{mark}0", "13029"])
    result, entry = ingest(write(tmp_path, lines))
    assert [(r[0], r[1], r[2], r[3]) for r in result.quarantine] == [(14, "non_numeric", "laser_adc", damaged[-5:])]
    assert entry["rows_kept"] == N - 1


@pytest.mark.parametrize("damaged, reason", [
    ("23,10023,20023,\t023", "malformed_row"),   # a digit damaged into a tab: kept as laser 23 ("tabs stripped")
    ("23,10023,20023,302\t", "malformed_row"),   # the last digit
    ("23,10023,\t0023,13023", "malformed_row"),
    ("23,10023,+0023,13023", "non_numeric"),     # into a '+': kept as 23 with no warning at all
    ("23,10023,-0023,13023", "adc_out_of_range"),
])
def test_a_digit_damaged_into_a_tab_or_sign_quarantines_its_row(tmp_path, damaged, reason):
    lines = adc_lines(50)
    lines[24] = damaged
    result, entry = ingest(write(tmp_path, lines))
    assert only_quarantined(result)[:2] == (25, reason) and entry["rows_kept"] == 49
    assert not any("tabs around fields" in w for w in entry["warnings"])


def test_tabs_and_plus_signs_are_repaired_where_they_are_the_files_habit(tmp_path):
    tabbed = [lines.replace(",", ",\t") for lines in adc_lines(50)]  # every row: a habit, not damage
    result, entry = ingest(write(tmp_path, tabbed))
    assert entry["rows_kept"] == 50 and any(w.startswith("tabs around fields stripped") for w in entry["warnings"])
    signed = physical_lines(50)
    signed[1:] = [",".join(f if f.startswith("-") else f"+{f}" for f in line.split(",")) for line in signed[1:]]
    result, entry = ingest(write(tmp_path, signed, name="signed.csv"))
    assert entry["rows_kept"] == 50  # printf("%+f"): every number signed
    lonely = physical_lines(50)
    lonely[24] = lonely[24].replace(",", ",+", 1)  # one '+' where no row has one: a digit damaged into it
    result, entry = ingest(write(tmp_path, lonely, name="lonely.csv"))
    assert only_quarantined(result)[:2] == (25, "malformed_row") and "'+'" in only_quarantined(result)[3]


def test_two_rows_of_one_tick_with_neither_side_known_are_both_quarantined(tmp_path):
    # a recording's only rows, tick 0 twice with other values (the second a copy of the first recording's row, sent
    # again): the last was kept, a copy of a row already kept (fuzz seed 14)
    lines = ["sample,v_adc,i_adc,laser_adc", "0,55744,41743,33497", "sample,v_adc,i_adc,laser_adc",
             "0,31010,33542,49489", "0,55744,41743,33497"]
    result, entry = ingest(write(tmp_path, lines))
    assert [r[:2] for r in result.quarantine] == [(4, "duplicate_tick"), (5, "duplicate_tick")]
    assert result.lines.tolist() == [2]
