"""Result rows as fmpy's CSV text (compiled, ftlm_cosim/csv_text.c), and as Parquet tables (pyarrow).

fmpy's CSV format (what ``fmpy.util.write_csv`` writes and ``fmpy.util.read_csv`` reads): a
header of double-quoted names, then one line per row, values separated by commas, each
value the shortest decimal text that reads back as the same double (fmpy writes
``str(value)``). Our values have the digits of Python's repr; the spelling is the one these
files had when pyarrow formatted them (``0.1``, ``1e-7``, ``1.2345678901234568e+17``, ``1`` for
1.0, ``-0``, ``nan``, ``inf``): only some exponents and integral values are spelled differently
from repr (``1e-7`` for ``1e-07``, ``1`` for ``1.0``), and every reader of fmpy's files
(``float()``, numpy, pandas) reads both. tests/test_csv_text.py compares the text with repr's
digits and with pyarrow's, tests/test_result_files.py the round trip bit for bit.

Formatting is the expensive part of recording; the compiled formatter runs without the GIL
(ctypes releases it), so the master formats one block of rows on a thread while it steps the
next (ftlm_cosim.result_writers.CsvWriter), reading the block as the loop recorded it. A column
whose values are bit-identical to an earlier column's in the block is formatted once per row and
copied.

The formatter lives in the master's compiled library (ftlm_cosim/_stepping, built by setup.py
from stepping.c and csv_text.c): no pyarrow is needed for the CSV; Parquet needs the parquet extra.
"""
from __future__ import annotations

import ctypes

import numpy as np

__all__ = ["csv_header", "format_csv_rows", "format_block_rows", "format_doubles", "arrow_table", "warm_up",
           "MAX_TEXT"]

MAX_TEXT = 25   # the longest text of a double: "-0.00000" and 17 digits (csv_text.c's FTLM_MAX_TEXT)

_PROTOTYPED = []


def _library():
    """The compiled library with the formatter's prototypes (FtlmError naming the reinstall if missing)."""
    from .stepping import library

    lib = library()
    if not _PROTOTYPED:
        lib.ftlm_csv_rows.restype = ctypes.c_int64
        lib.ftlm_csv_rows.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_ssize_t, ctypes.c_size_t,
                                      ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        lib.ftlm_double_texts.restype = ctypes.c_size_t
        lib.ftlm_double_texts.argtypes = [ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p]
        _PROTOTYPED.append(True)
    return lib


def csv_header(columns) -> bytes:
    """fmpy's header line: the names in double quotes, comma-separated."""
    return (",".join(f'"{c}"' for c in columns) + "\n").encode()


def arrow_table(columns_first: np.ndarray, names):
    """A pyarrow Table of float64 columns from an array of shape (columns, rows) (C order:
    each row of it is one contiguous column, taken without a copy). Needs the parquet extra
    (ftlm_cosim.result_writers.ParquetWriter checks for it before it creates a file)."""
    import pyarrow as pa

    return pa.Table.from_arrays([pa.array(c) for c in columns_first], names=list(names))


def format_csv_rows(columns_first: np.ndarray) -> memoryview:
    """The CSV lines (no header) of the rows whose columns are ``columns_first`` (columns x rows),
    as a bytes-like view (``bytes()`` of it for a bytes object): no copy of the text is made."""
    columns = np.ascontiguousarray(columns_first, dtype=np.float64)
    ncol, nrow = columns.shape
    return _csv_rows(columns, nrow, 1, np.arange(ncol, dtype=np.int64) * nrow)


def format_block_rows(block: np.ndarray, n: int, column_at: np.ndarray) -> memoryview:
    """The CSV lines of the first ``n`` rows of a writer's block (C order, one recorded row per
    row), output column j being the block's column ``column_at[j]``: read where the loop recorded
    them, without selecting the columns first."""
    if block.dtype != np.float64 or not block.flags.c_contiguous or not 0 <= n <= len(block):
        raise ValueError("format_block_rows: a C-order float64 block and at most its rows")
    column_at = np.ascontiguousarray(column_at, dtype=np.int64)
    if column_at.size and not (0 <= column_at.min() and column_at.max() < block.shape[1]):
        raise ValueError("format_block_rows: a column outside the block")
    return _csv_rows(block, n, block.shape[1], column_at)


def _csv_rows(values: np.ndarray, nrow: int, row_stride: int, column_at: np.ndarray) -> memoryview:
    ncol = len(column_at)
    if ncol == 0 or nrow == 0:
        return memoryview(b"")
    capacity = (MAX_TEXT + 1) * ncol * nrow   # each value's text and its separator
    # not zeroed (the formatter writes every byte it reports)
    out = np.empty(capacity, np.uint8)
    scratch = np.empty(3 * ncol, np.int64)
    written = _library().ftlm_csv_rows(values.ctypes.data, nrow, row_stride, ncol, column_at.ctypes.data,
                                       out.ctypes.data, capacity, scratch.ctypes.data)
    if written < 0:   # cannot happen with the capacity above; a wrong result must not go unnoticed
        raise RuntimeError(f"the CSV formatter refused {ncol} x {nrow} values in {capacity} bytes")
    return memoryview(out[:written])


def format_doubles(values) -> list[str]:
    """Each value's text as the CSV writes it (for tests and tools: one call for many values)."""
    values = np.ascontiguousarray(values, dtype=np.float64).ravel()
    if values.size == 0:
        return []
    out = np.empty(MAX_TEXT * values.size, np.uint8)
    ends = np.empty(values.size, np.int64)
    written = _library().ftlm_double_texts(values.ctypes.data, values.size, out.ctypes.data, ends.ctypes.data)
    text = out[:written].tobytes().decode("ascii")
    starts = np.concatenate(([0], ends[:-1]))
    return [text[s:e] for s, e in zip(starts.tolist(), ends.tolist())]


def warm_up() -> None:
    """Load the compiled library and set its prototypes (once per process, off the stepping thread)."""
    _library()
