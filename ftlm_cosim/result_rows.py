"""Result rows as fmpy's CSV text, and as Parquet tables, at C speed (pyarrow).

fmpy's CSV format (what ``fmpy.util.write_csv`` writes and ``fmpy.util.read_csv`` reads): a
header of double-quoted names, then one line per row, values separated by commas, each
value the shortest decimal text that reads back as the same double (fmpy writes
``str(value)``). pyarrow writes the same digits (the shortest round-trip representation,
e.g. ``0.1``, ``1e-7``, ``1.2345678901234568e+17``, ``-0``, ``nan``, ``inf``); only the
spelling of some exponents and of integral values differs from Python's repr (``1e-7``
for ``1e-07``, ``1`` for ``1.0``), and every reader of fmpy's files (``float()``,
numpy, pandas) reads both. tests/test_result_files.py checks the round trip bit for bit.

Formatting is the expensive part (about 0.1 us per value, against ~0.7 us with Python's
%-format); pyarrow releases the GIL while it formats, so the master formats one block of
rows on a thread while it steps the next (ftlm_cosim.result_writers.CsvWriter). A column whose
values are bit-identical to an earlier column's in the block is formatted once.
"""
from __future__ import annotations

import numpy as np

__all__ = ["csv_header", "format_csv_rows", "arrow_table", "warm_up"]


def csv_header(columns) -> bytes:
    """fmpy's header line: the names in double quotes, comma-separated."""
    return (",".join(f'"{c}"' for c in columns) + "\n").encode()


def arrow_table(columns_first: np.ndarray, names):
    """A pyarrow Table of float64 columns from an array of shape (columns, rows) (C order:
    each row of it is one contiguous column, taken without a copy)."""
    import pyarrow as pa

    return pa.Table.from_arrays([pa.array(c) for c in columns_first], names=list(names))


def format_csv_rows(columns_first: np.ndarray) -> bytes:
    """The CSV lines (no header) of the rows whose columns are ``columns_first`` (columns x rows)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    ncol, nrow = columns_first.shape
    if nrow == 0:
        return b""
    # Columns bit-identical to an earlier one (an input beside the output that drives it, a
    # constant) are formatted once: the distinct columns, end to end in one array, go through
    # one cast to text, and the table refers to slices of it. Two pyarrow calls per block
    # release the GIL (the cast, the join): the stepping thread holds the GIL between its FMI
    # calls (pythonfmu FMUs run Python inside them), so each re-acquisition here can wait.
    first, index, where = {}, [], []   # bit pattern -> piece; piece of each column; column of each piece
    for j, c in enumerate(columns_first):
        k = first.setdefault(c.tobytes(), len(first))   # bits: -0.0 and 0.0 differ, NaN payloads too
        if k == len(where):
            where.append(j)
        index.append(k)
    distinct = columns_first[where] if len(where) < ncol else columns_first
    text = _to_text(pa.array(distinct.ravel()))
    pieces = [text.slice(k * nrow, nrow) for k in range(len(where))]
    table = pa.Table.from_arrays([pieces[k] for k in index], names=[f"c{i}" for i in range(ncol)])
    sink = pa.BufferOutputStream()
    # quoting "none": the texts are numbers (no comma, quote or line break to escape)
    pacsv.write_csv(table, sink, pacsv.WriteOptions(include_header=False, quoting_style="none"))
    return sink.getvalue().to_pybytes()


def _to_text(values):
    """pyarrow's cast of doubles to their shortest round-trip text (the CSV writer's own).

    Through pyarrow's compute kernel directly: ``Array.cast`` would first import
    ``pyarrow.compute``, a Python module that takes ~0.2 s to import with the GIL held
    (it would stall the stepping thread once per process)."""
    import pyarrow as pa

    try:
        from pyarrow._compute import CastOptions, call_function
    except ImportError:   # another pyarrow layout: the public route
        return values.cast(pa.string())
    return call_function("cast", [values], CastOptions.safe(pa.string()))


def warm_up() -> None:
    """Format one value: pyarrow's first cast in a process sets up its kernels (~10 ms)."""
    format_csv_rows(np.zeros((1, 1)))
