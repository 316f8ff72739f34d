"""Property-based tests: whatever damage a valid log suffers, ingest keeps every promise
(``damage.check_damaged_log``); and the compiled scanner reads exactly what the reference path reads.

A bounded number of examples here (seconds); ``scripts/fuzz_ingest.py`` runs the same properties longer."""

from __future__ import annotations

from decimal import Decimal, localcontext

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from smasense.logs import reader

from damage import check_damaged_log, damaged_logs

FAST = settings(max_examples=80, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])


@FAST
@given(case=damaged_logs(), block_bytes=st.integers(5, 300))
def test_any_damage_ends_in_rows_or_a_clear_error(tmp_path_factory, case, block_bytes):
    data, valid, local = case
    check_damaged_log(tmp_path_factory.mktemp("fuzz"), data, valid, local, block_bytes)


@FAST
@given(case=damaged_logs(local_only=True), block_bytes=st.integers(5, 300))
def test_one_local_damage_loses_at_most_the_rows_it_touches(tmp_path_factory, case, block_bytes):
    data, valid, local = case
    check_damaged_log(tmp_path_factory.mktemp("local"), data, valid, local, block_bytes)


FIELD_TEXT = st.one_of(
    st.text(alphabet='0123456789+-.eE ",;\tx\r', max_size=24),
    st.floats(allow_nan=False, width=64).map(repr),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda x: f"{x:.{abs(hash(x)) % 20}g}"),
    st.integers(-10 ** 18, 10 ** 18).map(str),
    st.decimals(allow_nan=False, allow_infinity=False, places=7).map(str),
    st.builds(lambda m, f, e: f"{m}{f}e{e}", st.integers(-10 ** 7, 10 ** 7), st.sampled_from(["", ".", ".5", ".0625"]),
              st.integers(-40, 40)),
    st.builds(lambda m, z: f"{m}.{'0' * z}1", st.integers(0, 10 ** 6), st.integers(0, 25)),
)
# rows for the scanner's plain path (unsigned integers, as many as the header's columns) and what ends it early
PLAIN_TEXT = st.one_of(
    st.integers(0, 10 ** 16).map(str),
    st.builds(lambda m, end: f"{m}{end}", st.integers(0, 10 ** 6), st.sampled_from(["x", " ", ".", "\r", '"', "e1"])),
    st.builds(lambda z, m: "0" * z + str(m), st.integers(1, 3), st.integers(0, 999)),
)
# rows for the decimal path (physical units): [-]digits.digits around its limit of 15 digits (16 and 17 are
# the general path's), leading zeros, -0.0, numbers near a rounding tie, and the forms it leaves alone
DIGITS = st.text(alphabet="0123456789", min_size=1, max_size=9)
DECIMAL_TEXT = st.one_of(
    st.builds(lambda sign, i, f: f"{sign}{i}.{f}", st.sampled_from(["", "-"]), DIGITS,
              st.text(alphabet="0123456789", min_size=1, max_size=16)),
    st.builds(lambda m, k: f"{str(m)[:-k]}.{str(m)[-k:]}", st.integers(10 ** 13, 10 ** 17 - 1), st.integers(1, 13)),
    st.builds(lambda x, k: f"{x:.{k}f}", st.floats(-1e6, 1e6), st.integers(0, 16)),
    st.builds(lambda sign, z, k: f"{sign}0.{'0' * z}{k}", st.sampled_from(["", "-"]), st.integers(0, 14),
              st.integers(0, 10 ** 6)),
    st.builds(lambda m, end: f"{m}{end}", st.integers(-10 ** 6, 10 ** 6).map(lambda m: f"{m / 1000:.3f}"),
              st.sampled_from(["", "", "", ".", "e1", "e-22", " ", "x", "\r"])),
    st.sampled_from(["-0", "-0.0", "-00.000", "0.0", "00.5", ".5", "5.", "+1.5", "-", "-.5", "--1.0", "1..5"]),
)
# long numbers (beyond the exact case: more than 15 significant digits, an exponent beyond 22 or of more than 3
# digits): what pandas' to_csv writes (repr, 17 digits), subnormals, overflow to inf, -0.0, leading zeros,
# mantissas of 16 to 40 digits, numbers near the LONG_NUMBER_BYTES limit and beyond it, and the damaged forms
# that must stay the reference path's (an exponent without digits, two decimal marks, a bare mark)
def _near_halfway(x: float, digits: int, nudge: int) -> str:
    """The midpoint of ``x`` and the next double up, to ``digits`` significant digits, its last digit moved by
    ``nudge``: the texts whose rounding is hardest to get right."""
    text = f"{(Decimal(x) + Decimal(float(np.nextafter(x, np.inf)))) / 2:.{digits - 1}e}"
    mantissa, exponent = text.split("e")
    return f"{mantissa[:-1]}{(int(mantissa[-1]) + nudge) % 10}e{exponent}"


def _exact_tie(x: float) -> str:
    """The exact midpoint of ``x`` (2**49 to 2**54: few enough digits) and the next double up: a tie, rounded to
    the even one."""
    with localcontext() as exact:
        exact.prec = 100
        return str((Decimal(x) + Decimal(float(np.nextafter(x, np.inf)))) / 2)


LONG_TEXT = st.one_of(
    st.floats(2.0 ** 49, 2.0 ** 54).map(_exact_tie),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.builds(_near_halfway, st.floats(1e-24, 1e18), st.integers(16, 19), st.sampled_from([0, 0, 1, -1])),
    st.floats(min_value=0.0, max_value=1e-300, allow_subnormal=True).map(lambda x: f"{x:.17g}"),
    st.builds(lambda sign, m, e: f"{sign}{m}e{e}", st.sampled_from(["", "-", "+"]),
              st.integers(10 ** 15, 10 ** 40).map(str), st.integers(-420, 420)),
    st.builds(lambda sign, z, m, k: f"{sign}{'0' * z}{str(m)[:k]}.{str(m)[k:]}", st.sampled_from(["", "-"]),
              st.integers(0, 3), st.integers(10 ** 15, 10 ** 25), st.integers(0, 10)),
    st.builds(lambda z, m: f"0.{'0' * z}{m}", st.integers(0, 50), st.integers(1, 10 ** 19)),
    st.builds(lambda m, e: f"{m}e{e}", st.sampled_from(["1", "1.5", "-0.0", "9.999999999999999999"]),
              st.sampled_from(["0005", "-0005", "+0308", "-0324", "00000000000000000001", "400", "-400", "23"])),
    st.builds(lambda k: "1" * k, st.integers(55, 70)),
    st.sampled_from(["-0.00000000000000000", "0.30000000000000004e", "0.30000000000000004e+", "1.0000000000000000.4",
                     "12345678901234567.", "1" * 400, "0." + "0" * 400 + "1", "-0e-400", "4.9406564584124654e-324",
                     "2.4703282292062328e-324", "1.7976931348623158e308", "1.7976931348623159e308"]),
)
ROWS = st.one_of(st.lists(FIELD_TEXT, min_size=3, max_size=5), st.lists(PLAIN_TEXT, min_size=4, max_size=4),
                 st.lists(DECIMAL_TEXT, min_size=4, max_size=4), st.lists(LONG_TEXT, min_size=4, max_size=4),
                 st.lists(st.one_of(LONG_TEXT, DECIMAL_TEXT), min_size=4, max_size=4))


@settings(max_examples=300, deadline=None, derandomize=True)
@given(fields=st.lists(ROWS, min_size=1, max_size=20),
       delimiter=st.sampled_from([",", ";"]), scan=st.sampled_from([reader._scan, reader._scan_decimals_first]),
       localized=st.booleans(), long_capacity=st.sampled_from([None, None, 0, 5]))
def test_the_scanner_reads_exactly_what_the_reference_path_reads(fields, delimiter, scan, localized, long_capacity):
    """Both scanners (integer lines tried first: ADC logs; decimal lines first: physical units); ``localized``: a
    ';' file's numbers written with its decimal comma; ``long_capacity``: room for that many long numbers (the
    lines past it go to the reference path)."""
    decimal = "," if delimiter == ";" else "."
    if localized:
        fields = [[f.replace(".", decimal) for f in row] for row in fields]
    header = ["sample", "v_adc", "i_adc", "laser_adc"]
    fmt = reader.format_from_header(reader.Path("x.csv"), header, [], delimiter, decimal)
    block = "".join(delimiter.join(row) + "\n" for row in fields).encode()
    n = block.count(b"\n") + 2
    values, flags = np.full((n, 4), np.nan), np.zeros(n, np.uint8)
    spans = np.zeros((n, 2), np.int64)
    count, end = reader.scan_block(scan, np.frombuffer(block, np.uint8), 0, ord(delimiter), ord(decimal), fmt.slot,
                                   values, flags, spans, np.zeros(8, np.int64), 0,  # every repair a habit
                                   long_capacity)
    assert end == len(block)
    lines = block.split(b"\n")
    for k in range(count):
        if flags[k] == reader._SLOW:
            continue
        raw = lines[k]
        kind, content = reader._parse_line(raw, fmt)
        assert kind == "row", (raw, kind, content)
        expected, state = reader.parse_tokens(content, decimal)
        assert (state == reader.OK).all(), (raw, state)
        np.testing.assert_array_equal(values[k], expected)
        assert (np.signbit(values[k]) == np.signbit(expected)).all(), raw


_BARE = [b"0", b"7", b"12", b"-", b"+", b".", b"e", b",", b";", b"\r", b"x", b"\xc3\xa9", b"\xff", b"nan", b""]


@settings(max_examples=400, deadline=None, derandomize=True)
@given(line=st.one_of(st.lists(st.sampled_from(_BARE), max_size=24),   # most often the shortcut's lines
                      st.lists(st.sampled_from(_BARE + [b"\t", b" ", b'"']), max_size=24)).map(b"".join),
       delimiter=st.sampled_from([",", ";", "\t"]), variant=st.sampled_from(["adc", "physical"]),
       columns=st.sampled_from([4, 5]),
       fields=st.lists(st.sampled_from([b"0", b"12", b"-", b""]), min_size=4, max_size=6),
       end=st.sampled_from([b"", b"\r"]))
def test_the_habit_checks_shortcut_for_a_bare_line_is_what_parsing_it_gives(line, delimiter, variant, columns,
                                                                            fields, end):
    """``_field_spacing`` and ``_repairs_of`` answer a line without whitespace, quotes or repair characters
    without parsing it (a fifth of a clean log's ingest): the same as parsing it, on any line, and on a row of
    4 to 6 fields that ends in its delimiter (the trailing-delimiter repair: a bare line the shortcut must leave to
    parsing, as it does a line with a '+', a quote or whitespace)."""
    names = (["sample", "v_adc", "i_adc", "laser_adc"] if variant == "adc" else ["t_s", "v_V", "i_mA", "laser_mm"])
    fmt = reader.format_from_header(reader.Path("x.csv"), names + ["note"] * (columns - 4), [], delimiter)
    builder = reader._ChunkBuilder(fmt, reader.ReadNotes())
    trailing = delimiter.encode().join(fields) + delimiter.encode() + end
    for raw in (line, trailing):
        body = raw.rstrip(b"\r")
        assert builder._field_spacing(body) == builder._parsed_field_spacing(body), raw
        assert builder._repairs_of(raw) == builder._parsed_repairs_of(raw), raw
