"""The result CSV's compiled number formatter (ftlm_cosim/csv_text.c): every text reads back as
the same double, has exactly the digits of Python's repr (the shortest that read back, the
nearest of them to the value), and is spelled as pyarrow spelled the result files before
(pyarrow's own cast to text, while the test extra installs it)."""
from __future__ import annotations

import math
import struct
import sys
from pathlib import Path

import numpy as np
import pytest

from ftlm_cosim import pow10_table
from ftlm_cosim.result_rows import MAX_TEXT, format_block_rows, format_csv_rows, format_doubles

ROOT = Path(__file__).resolve().parents[1]


def _bits(values):
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)


def _digits(text):
    """The significant digits of a decimal literal: sign, point, exponent and padding zeros removed."""
    mantissa = text.lstrip("-").partition("e")[0].replace(".", "")
    return mantissa.strip("0") or "0"


def _pyarrow_texts(values):
    """pyarrow's cast of the doubles to text (the CSV writer's before ours), or None without pyarrow."""
    try:
        import pyarrow as pa
    except ImportError:
        return None
    try:
        from pyarrow._compute import CastOptions, call_function
    except ImportError:
        return pa.array(values).cast(pa.string()).to_pylist()
    return call_function("cast", [pa.array(values)], CastOptions.safe(pa.string())).to_pylist()


def _check(values, against_repr=True):
    """Every text: pyarrow's, reads back bit for bit, the digits of repr (the shortest)."""
    values = np.ascontiguousarray(values, dtype=np.float64)
    texts = format_doubles(values)
    assert len(texts) == len(values)
    expected = _pyarrow_texts(values)
    if expected is not None:   # the test extra installs pyarrow; without it the other checks still run
        wrong = [(repr(float(v)), t, e) for v, t, e in zip(values, texts, expected) if t != e]
        assert not wrong, f"{len(wrong)} texts differ from pyarrow's, e.g. (value, ours, pyarrow's): {wrong[:5]}"
    nan = np.isnan(values)
    assert all(t == "nan" for t in np.array(texts, dtype=object)[nan])
    back = np.array(texts, dtype=object)[~nan].astype(np.float64)
    assert np.array_equal(_bits(back), _bits(values[~nan])), "a text does not read back as its double"
    assert max(map(len, texts)) <= MAX_TEXT
    if against_repr:
        finite = np.isfinite(values)
        ours = np.array(texts, dtype=object)[finite].tolist()
        wrong = [(r, t) for r, t in zip(map(repr, values[finite].tolist()), ours) if _digits(r) != _digits(t)]
        assert not wrong, f"{len(wrong)} texts have other digits than repr's, e.g. (repr, ours): {wrong[:5]}"
    return texts


def _with_neighbours(values):
    values = np.asarray(values, dtype=np.float64)
    with np.errstate(over="ignore"):   # the largest double's neighbour above is inf: one more edge case
        return np.concatenate([values, np.nextafter(values, np.inf), np.nextafter(values, -np.inf)])


def test_the_spelling_of_typical_values():
    values = [0.0, -0.0, 1.0, -1.0, 10.0, 0.1, 0.5, 2.5, 100.0, 123456789.0, 1e9, 1e10, 1234567890123.0,
              0.001, 1e-5, 1e-6, 1.5e-6, 1e-7, 1.5e-7, 1e16, 1e21, 1e22, 1e100, 1e-100, 1.2345678901234568e17,
              5e-324, 1.7976931348623157e308, math.nan, -math.nan, math.inf, -math.inf]
    assert _check(values) == [
        "0", "-0", "1", "-1", "10", "0.1", "0.5", "2.5", "100", "123456789", "1000000000", "1e+10",
        "1.234567890123e+12", "0.001", "0.00001", "0.000001", "0.0000015", "1e-7", "1.5e-7", "1e+16", "1e+21",
        "1e+22", "1e+100", "1e-100", "1.2345678901234568e+17", "5e-324", "1.7976931348623157e+308",
        "nan", "nan", "inf", "-inf"]


def test_edge_cases_zero_subnormals_extremes_powers_and_integers():
    tiny = struct.unpack("<d", struct.pack("<Q", 1))[0]
    subnormals = [tiny * n for n in (*range(1, 1000), 2 ** 20 + 1, 2 ** 51, 2 ** 52 - 1)]
    powers_of_two = [math.ldexp(1.0, e) for e in range(-1074, 1024)]   # also the uneven intervals below them
    powers_of_ten = [float(f"1e{e}") for e in range(-323, 309)]
    integers = [float(n) for n in (*range(0, 2001), *(2 ** 53 - n for n in range(1, 200)), 2 ** 53, 2 ** 53 + 2,
                                   *(10 ** e for e in range(16, 23)), *(3 * 10 ** e for e in range(16, 23)))]
    # exact ties between the two shortest candidates, in [2^50, 2^51): ...x.25 and ...x.75 go to the even digit
    ties = [2.0 ** 50 + n + f for n in (0, 1, 12345, 2 ** 49) for f in (0.25, 0.75)]
    extremes = [2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308, 0.1, 0.2, 0.3,
                1.0 / 3.0, 2.0 / 3.0, 0.30000000000000004, 9007199254740993.0, 123456789012345678.0]
    values = np.array(subnormals + powers_of_two + powers_of_ten + integers + ties + extremes)
    _check(np.concatenate([_with_neighbours(values), -values]))
    assert format_doubles([2.0 ** 50 + 0.25, 2.0 ** 50 + 0.75]) == ["1.1258999068426242e+15", "1.1258999068426248e+15"]


def test_millions_of_random_bit_patterns():
    rng = np.random.default_rng(20261222)
    patterns = rng.integers(0, 2 ** 64, 2_000_000, dtype=np.uint64, endpoint=False).view(np.float64)
    # and values like a simulation's: short decimals, times on a grid, values near 1
    grid = np.arange(200_000) * 0.001
    near_one = 1.0 + rng.standard_normal(200_000) * 1e-3
    _check(np.concatenate([patterns, grid, near_one]))


def test_csv_rows_are_the_texts_joined_and_repeated_columns_are_copied():
    rng = np.random.default_rng(5)
    distinct = rng.integers(0, 2 ** 64, (6, 300), dtype=np.uint64).view(np.float64)
    distinct[1] = -0.0
    distinct[2] = 0.0   # differs from column 1 only in the sign of zero
    columns = distinct[[0, 1, 2, 0, 3, 3, 4, 5, 1, 0]]
    text = bytes(format_csv_rows(columns)).decode("ascii")
    texts = np.array(format_doubles(columns.ravel()), dtype=object).reshape(columns.shape)
    assert text == "".join(",".join(row) + "\n" for row in texts.T)
    assert format_csv_rows(np.empty((3, 0))) == b"" and format_csv_rows(np.empty((0, 3))) == b""


def test_a_block_is_formatted_where_the_loop_recorded_it():
    """The writer's route (format_block_rows: the block row by row, the output columns picked in C)
    gives the bytes of the selected columns formatted (format_csv_rows)."""
    from ftlm_cosim.result_writers import RowLayout

    rng = np.random.default_rng(8)
    layout = RowLayout(7, np.array([0.25, -0.0]), np.array([0, 3, 1, 3, 7, 8, 2, 5, 5, 6]), 40)
    block = layout.new_block()
    block[:, :7] = rng.integers(0, 2 ** 64, (40, 7), dtype=np.uint64).view(np.float64)
    block[:, 2] = block[:, 1]   # an input beside the output that drives it
    for n in (40, 13, 1, 0):
        expected = bytes(format_csv_rows(layout.select_columns(block, n)))
        assert bytes(format_block_rows(block, n, layout.col_index)) == expected
    with pytest.raises(ValueError):
        format_block_rows(block, 3, [0, 9])   # no column 9
    with pytest.raises(ValueError):
        format_block_rows(np.asfortranarray(block), 3, [0, 1])


def test_csv_rows_equal_the_bytes_pyarrow_wrote():
    """The CSV lines as the writer made them with pyarrow: its cast to text, joined by its CSV writer."""
    pa = pytest.importorskip("pyarrow")
    pacsv = pytest.importorskip("pyarrow.csv")
    rng = np.random.default_rng(11)
    columns = rng.integers(0, 2 ** 64, (8, 500), dtype=np.uint64).view(np.float64).copy()
    columns[3] = np.arange(500) * 0.001
    columns[5] = columns[3]
    columns[6] = [1e-7, -0.0, np.inf, -np.inf, np.nan] * 100
    table = pa.Table.from_arrays([pa.array(_pyarrow_texts(c)) for c in columns], names=[f"c{i}" for i in range(8)])
    sink = pa.BufferOutputStream()
    pacsv.write_csv(table, sink, pacsv.WriteOptions(include_header=False, quoting_style="none"))
    assert bytes(format_csv_rows(columns)) == sink.getvalue().to_pybytes()


def test_the_table_of_powers_of_ten_is_the_generators():
    header = (ROOT / "ftlm_cosim" / "pow10_table.h").read_text()
    assert header == pow10_table.header(), "regenerate: python -m ftlm_cosim.pow10_table > ftlm_cosim/pow10_table.h"
    # the table's entries against 10^-k directly: the first 126 bits, rounded up
    for k in (-324, -1, 0, 1, 22, 23, 292):
        g = pow10_table.g(-k)
        assert 1 << 125 <= g < 1 << 126
        shift = 125 - pow10_table.floor_log2_pow10(-k)
        exact_numerator, exact_denominator = (10 ** -k << max(shift, 0), 1 << max(-shift, 0)) if k <= 0 else \
            (1 << shift, 10 ** k)
        assert (g - 1) * exact_denominator <= exact_numerator < g * exact_denominator


def test_the_formatter_works_without_pyarrow(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)   # what the core install sees
    assert bytes(format_csv_rows(np.array([[0.1, 1e-7], [-0.0, 3.0]]))) == b"0.1,-0\n1e-7,3\n"
