"""The compiled scanner's conversion of long numbers (16 to 19 significant digits, what pandas' ``to_csv`` writes;
exponents beyond Clinger's exact case), bit for bit against Python's ``float``: the Eisel-Lemire path
(``reader._eisel_lemire``), its exact fallbacks where it cannot decide (``reader._decimal_to_double``), and the
numpy cast beyond them (subnormals, overflow). Each test builds its texts from a fixed seed and runs them through
``reader.scan_block``, as ingest does."""

from __future__ import annotations

import random
import warnings
from decimal import Decimal

import numpy as np
from numba import njit

from smasense.logs import reader

HEADER = ["sample", "v_adc", "i_adc", "laser_adc"]
FMT = reader.format_from_header(reader.Path("x.csv"), HEADER, [], ",", ".")
MIN_NORMAL = 2.0 ** -1022


def scanned(texts: list[str], long_capacity: int | None = None, scan=reader._scan_decimals_first):
    """The scanner's value of each text (four to a line) and whether its line stayed on the compiled path.
    ``long_capacity=0``: no room for long numbers (those left to the numpy cast): their lines go to the reference
    path, so a line still compiled was converted in the scanner itself."""
    texts = texts + ["0"] * (-len(texts) % 4)
    block = "".join(",".join(texts[k:k + 4]) + "\n" for k in range(0, len(texts), 4)).encode()
    lines = len(texts) // 4
    values, flags = np.full((lines + 1, 4), np.nan), np.zeros(lines + 1, np.uint8)
    count, end = reader.scan_block(scan, np.frombuffer(block, np.uint8), 0, ord(","), ord("."), FMT.slot, values,
                                   flags, np.zeros((lines + 1, 2), np.int64), np.zeros(8, np.int64), 0, long_capacity)
    assert (count, end) == (lines, len(block))
    return values[:lines][:, FMT.slot].ravel(), np.repeat(flags[:lines] != reader._SLOW, 4)


def assert_bits_of_float(texts: list[str], values: np.ndarray) -> None:
    """``values`` hold exactly the bits of ``float(text)`` (sign of zero included)."""
    expected = np.array([float(t) for t in texts])
    wrong = np.flatnonzero(values[:len(texts)].view(np.int64) != expected.view(np.int64))
    assert len(wrong) == 0, [(texts[k], values[k], expected[k]) for k in wrong[:5]]


def random_texts(rng: random.Random, count: int) -> list[str]:
    """16 to 19 significant digits, half in plain decimal form (``[-]digits.digits``, ``0.000digits``, an
    integer: what ``to_csv`` writes for values from 1e-4 to 1e16, the scanner's decimal lines), half with an
    exponent, the value's decimal exponent anywhere from -343 to 309 (the Eisel-Lemire table's range and one
    beyond, with subnormals and overflow at its ends)."""
    texts = []
    for k in range(count):
        digits = rng.randint(16, 19)
        m = str(rng.randrange(10 ** (digits - 1), 10 ** digits))
        sign = "-" if rng.random() < 0.3 else ""
        if k % 2:
            texts.append(f"{sign}{m[0]}.{m[1:]}e{rng.randint(-343, 309) + digits - 1}")
            continue
        frac = rng.randint(0, digits + 4)  # digits after the point: up to 4 zeros before m's
        texts.append(sign + (m if frac == 0 else f"{m[:-frac]}.{m[-frac:]}" if frac < digits else
                             f"0.{'0' * (frac - digits)}{m}"))
    return texts


def test_random_16_to_19_digit_numbers_read_as_float_does():
    rng = random.Random(14)
    texts = random_texts(rng, 240_000)
    values, _ = scanned(texts)
    assert_bits_of_float(texts, values)
    values, _ = scanned(texts, scan=reader._scan)  # the ADC scanner: integer lines tried first
    assert_bits_of_float(texts, values)
    values, _ = scanned(texts, scan=reader._scan_long_decimals)  # fractions read by words
    assert_bits_of_float(texts, values)


def test_numbers_of_up_to_18_digits_of_a_normal_value_stay_in_the_scanner():
    """The speed promise: no long number left to the numpy cast (nor a line to the reference path) for any
    normal value of up to 18 digits, and the values still exactly ``float``'s."""
    rng = random.Random(15)
    texts = [t for t in random_texts(rng, 80_000) if len(t.split("e")[0].strip("-").replace(".", "").lstrip("0")) <= 18
             and MIN_NORMAL <= abs(float(t)) < np.inf]
    for scan in (reader._scan_decimals_first, reader._scan_long_decimals):
        values, compiled = scanned(texts, long_capacity=0, scan=scan)
        assert compiled[:len(texts)].all(), [t for t, c in zip(texts, compiled) if not c][:5]
        assert_bits_of_float(texts, values)


def exact_ties(rng: random.Random, count: int) -> list[tuple[int, int]]:
    """(mantissa, e10): decimal numbers of at most 18 digits exactly half way between two adjacent doubles:
    t * 2**q for an odd 54-bit t (its neighbours (t -+ 1) * 2**q have 53 bits), q from -2 to 5 (beyond, the
    text takes more digits), written as t * 5**-q / 10**-q, or as an integer, padded with a zero to shift the
    decimal exponent where the digits allow."""
    ties = []
    while len(ties) < count:
        t, q = rng.randrange(2 ** 53 + 1, 2 ** 54, 2), rng.randint(-2, 5)
        mant, e10 = (t << q, 0) if q >= 0 else (t * 5 ** -q, q)
        if rng.random() < 0.5 and mant * 10 < 10 ** 18:
            mant, e10 = mant * 10, e10 - 1
        if mant < 10 ** 18:
            ties.append((mant, e10))
    return ties


def as_text(mant: int, e10: int, form: int) -> str:
    """``mant * 10**e10`` in plain decimal form (form 0: the scanner's decimal lines), or with an exponent after
    all digits (1) or after the first (2)."""
    digits = str(mant)
    if form == 0:
        return f"{digits[:e10]}.{digits[e10:]}" if e10 < 0 else digits
    return f"{digits}e{e10}" if form == 1 else f"{digits[0]}.{digits[1:]}e{e10 + len(digits) - 1}"


def test_exact_ties_round_to_even_and_the_fallback_decides_those_eisel_lemire_cannot():
    """A tie rounds to the neighbour with an even last bit. Eisel-Lemire rounds its 54 leading bits half up, so
    it must give up on each tie whose even neighbour is the lower one (its "cannot decide" test: the product
    exactly half way): there the exact fallback (``_divide_pow10``, an int64 converted) decides; all in the
    scanner (no line left to the reference path)."""
    ties = exact_ties(random.Random(16), 6000)
    texts = [as_text(m, e, k % 3) for k, (m, e) in enumerate(ties)]
    exact = [Decimal(m).scaleb(e) for m, e in ties]
    rounds_down = [float(t) < x for t, x in zip(texts, exact)]
    assert 0.4 < np.mean(rounds_down) < 0.6  # both kinds, about half each
    values, compiled = scanned(texts, long_capacity=0)
    assert compiled[:len(texts)].all()
    assert_bits_of_float(texts, values)
    gave_up = [reader._eisel_lemire(m, e) == -1.0 for m, e in ties]
    assert sum(g for g, down in zip(gave_up, rounds_down) if down) == sum(rounds_down)  # the fallback ran on each
    assert all(reader._decimal_to_double(m, e) == float(t) for (m, e), t in zip(ties, texts))


def test_ties_beyond_the_fallback_are_left_to_the_numpy_cast():
    """m * 10**e10 = (m * 5**e10) * 2**e10 is a tie where m * 5**e10 is odd and of 54 bits; from e10 = 19 on
    it is beyond an int64, so where Eisel-Lemire gives up the scanner leaves the text to the numpy cast (a long
    number), which rounds it to even too."""
    texts = []
    for e10 in range(19, 24):
        odd = [m for m in range(-(-2 ** 53 // 5 ** e10), 2 ** 54 // 5 ** e10 + 1) if m % 2][:20]
        texts += [f"{m}{'0' * (16 - len(str(m)))}e{e10 - 16 + len(str(m))}" for m in odd]  # 16 digits
    rounds_down = [float(t) < Decimal(t) for t in texts]
    assert 0 < sum(rounds_down) < len(texts)
    for text, down in zip(texts, rounds_down):
        mant, e10 = (int(part) for part in text.split("e"))
        assert reader._decimal_to_double(mant, e10) == (-1.0 if down else float(text)), text
    values, _ = scanned(texts)
    assert_bits_of_float(texts, values)


def near_halfway(x: float, digits: int, nudge: int) -> str:
    """The midpoint of ``x`` and the next double up, to ``digits`` significant digits, its last digit moved by
    ``nudge``: the texts whose rounding is hardest to get right (truncating instead of rounding is wrong on
    half of them)."""
    text = f"{(Decimal(x) + Decimal(float(np.nextafter(x, np.inf)))) / 2:.{digits - 1}e}"
    mantissa, exponent = text.split("e")
    return f"{mantissa[:-1]}{(int(mantissa[-1]) + nudge) % 10}e{exponent}"


def test_texts_near_half_way_between_two_doubles():
    rng = random.Random(17)
    xs = [rng.uniform(0.5, 1.0) * 10.0 ** rng.randint(-300, 300) for _ in range(20_000)]
    xs += [rng.uniform(1e-4, 1e16) for _ in range(20_000)]  # what to_csv writes without an exponent
    texts = [near_halfway(x, rng.randint(16, 19), rng.choice([-1, 0, 0, 1])) for x in xs]
    texts[20_000:] = [rng.choice(["", "-"]) + format(Decimal(t), "f") for t in texts[20_000:]]  # in plain form
    values, _ = scanned(texts)
    assert_bits_of_float(texts, values)


def test_subnormal_huge_and_negative_zero():
    texts = ["4.9406564584124654e-324", "2.4703282292062327e-324", "2.4703282292062328e-324", "1e-400",
             "2.2250738585072009e-308", "2.2250738585072011e-308", "2.2250738585072014e-308", "-2.225073858507201e-308",
             "1.7976931348623157e308", "1.7976931348623158e308", "1.7976931348623159e308", "-9.9999999999999999e308",
             "123456789012345678e-340", "123456789012345678e290", "999999999999999999e-342", "1000000000000000000e290",
             "-0.0", "-0.00000000000000000", "-0e-400", "0e999", "-0.000000000000000000000000000000",
             "0.0000000000000000",
             "-1.0000000000000000e-320", "1.0000000000000000e-307", "9.999999999999999e307", "1e308"]
    values, _ = scanned(texts)
    assert_bits_of_float(texts, values)
    # a subnormal or infinite result is not Eisel-Lemire's (nor the fallback's): the numpy cast's
    assert reader._decimal_to_double(49406564584124654, -340) == -1.0
    assert reader._decimal_to_double(17976931348623159, 292) == -1.0
    assert reader._decimal_to_double(22250738585072014, -324) == float("2.2250738585072014e-308")


def test_an_overflowing_long_number_is_inf_without_a_warning():
    """CPython's parser raises the CPU's overflow flag for some texts beyond the largest double (its scaling
    overflows); numpy's cast then warned "overflow encountered in cast". The value is inf, as ``float`` gives."""
    texts = ["999999999999999e310", "9999999999999999e309", "-99999999999999999e308", "1.5"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        values, _ = scanned(texts)
    assert_bits_of_float(texts, values)


def decimal_line(texts: list[str]) -> tuple[int, np.ndarray]:
    """``reader._decimal_line`` (the physical-unit scanner's fast form) on one line of four ``texts``: the position
    it returns (-1: the line is left to the general scanner) and the values it wrote."""
    block = (",".join(texts) + "\n").encode()
    values = np.full((1, 4), np.nan)
    end = reader._decimal_line(np.frombuffer(block, np.uint8), 0, ord(","), ord("."), FMT.slot, values, 0)
    return end, values[0][FMT.slot]


def test_an_integer_part_too_long_for_the_mantissa_is_not_wrapped():
    # review rev14g G2: the integer part was gathered into an int64 without a digit limit: 2**64 wrapped to 0, and
    # "18446744073709551616.5" was kept as 0.5 (its leading-zero skip applied as for a number below 1)
    texts = ["18446744073709551616.5", "-36893488147419103232.25", "5.0", "0.5"]
    assert decimal_line(texts)[0] == -1  # left to the general scanner, which reads them as float does
    texts += ["1.8446744073709551616", "-184467440737095516160.0", "0.25", "1.0"]
    values, compiled = scanned(texts)
    assert compiled.all()
    assert_bits_of_float(texts, values)


def test_long_numbers_below_one_stay_on_the_decimal_lines_fast_form():
    # review rev14g G3: pandas' to_csv writes 17 significant digits after the zeros of a value below 0.1
    # (0.0024434410620279845): those zeros are not digits of the mantissa, so the line is the fast form's
    texts = ["0.0024434410620279845", "0.012345678901234567", "-0.00098765432109876543", "0.000"]
    end, values = decimal_line(texts)
    assert end == len(",".join(texts)) + 1
    assert_bits_of_float(texts, values)
    values, compiled = scanned(texts * 8, scan=reader._scan_long_decimals)  # (a block's end: 16 bytes left)
    assert compiled.all()
    assert_bits_of_float(texts * 8, values)


def test_the_scanner_of_long_fractions_is_taken_for_pandas_to_csv_numbers_only():
    # a choice of speed (both scanners give float's bits, tests above): wrong, DAQ decimals were read 5 % slower
    to_csv = b"".join(b"%.3f,%r,%r,%r\n" % (k / 1000, 0.1 * k + 1 / 3, 4.98665084916 + k / 7, -k / 9e5)
                      for k in range(1, 40))
    daq = b"".join(b"%.3f,%.5f,%.4f,%.5f\n" % (k / 1000, 0.1 * k, 4.98 + k / 7, -k / 9e5) for k in range(1, 40))
    assert reader._long_fractions(np.frombuffer(to_csv, np.uint8), ".")
    assert not reader._long_fractions(np.frombuffer(daq, np.uint8), ".")
    assert reader._long_fractions(np.frombuffer(to_csv.replace(b".", b"_").replace(b",", b";").replace(b"_", b","),
                                                np.uint8), ",")


def test_eight_digits_at_once_count_and_value_as_the_digit_loop():
    """``reader._eight_digits`` (8 bytes at once) against the digits' count and value read one by one: every
    run of 0 to 8 digits followed by each byte value that is no digit (the bytes next to '0'..'9', ':' and '/',
    and those whose low nibble is a digit's, 0xB5, 0x35 with another high nibble), and random bytes."""
    rng = random.Random(18)
    others = [b for b in range(256) if not 48 <= b <= 57]
    words = []
    for count in range(9):
        for other in others:
            digits = bytes(rng.choice(b"0123456789") for _ in range(count))
            words.append((digits + bytes([other]) + bytes(rng.randrange(256) for _ in range(7)))[:8])
    words += [bytes(rng.randrange(256) for _ in range(8)) for _ in range(2000)]
    got = _eight_digits_of(np.array([int.from_bytes(word, "little") for word in words], dtype=np.uint64))
    for word, count, value in zip(words, *got):
        expected = next((k for k, b in enumerate(word) if not 48 <= b <= 57), 8)
        assert (count, value) == (expected, int(word[:expected]) if expected else 0), word


@njit
def _eight_digits_of(words):
    """``reader._eight_digits`` (an intrinsic: callable in compiled code only) of each word."""
    counts, values = np.empty(len(words), np.int64), np.empty(len(words), np.int64)
    for k in range(len(words)):
        counts[k], values[k] = reader._eight_digits(words[k])
    return counts, values
