"""Where the master's rows go: fmpy's CSV, Parquet, or memory (ftlm_cosim.master records them).

The compiled loop (ftlm_cosim/stepping.c) records each row, the state vector X = [time, Y, U],
straight into the current block of a writer (:class:`BlockWriter`: ``room()`` says where,
``advance(n)`` that n rows are there); a full block goes to the writer, which selects the
output columns (:class:`RowLayout`) and keeps, formats or encodes them:

* :class:`MemoryWriter`: the rows as one array (``Simulation.run()`` without an output);
* :class:`CsvWriter`: fmpy's CSV, formatted on a helper thread (ftlm_cosim.result_rows);
* :class:`ParquetWriter`: float64 columns in Parquet row groups (pyarrow).

Files go through ftlm_io.atomic.RecordFile (exclusive temporary file under the output's lock,
renamed on success; on failure kept as ``<stem>.partial<suffix>``, see :func:`partial_path`).
"""
from __future__ import annotations

import collections
from pathlib import Path

import numpy as np

__all__ = ["RowLayout", "BlockWriter", "MemoryWriter", "CsvWriter", "ParquetWriter", "result_writer", "partial_path"]


class RowLayout:
    """How a recorded row maps to output columns.

    A recorded row is the master's state vector X (time, outputs, inputs) followed by
    the constant columns; output column j is recorded column ``col_index[j]``.
    The stepping loop copies X into a block of ``flush_rows`` rows; constants are filled in once.
    """

    def __init__(self, nx, constants, col_index, flush_rows):
        self.nx = nx
        self.constants = constants
        self.col_index = col_index
        self.flush_rows = flush_rows

    def new_block(self):
        """An empty block (C order: the stepping loop writes whole rows), constants filled in."""
        block = np.empty((self.flush_rows, self.nx + len(self.constants)))
        block[:, self.nx:] = self.constants
        return block

    def select(self, block, n):
        return block[:n].take(self.col_index, axis=1)

    def select_columns(self, block, n):
        """The output columns of the first ``n`` rows, one contiguous array per column."""
        return block[:n].T.take(self.col_index, axis=0)


class BlockWriter:
    """What the writers share: the block of rows the stepping loop records into.

    ``room()``: where the next row goes (its address), how many rows fit before the block is
    full, the row stride in doubles; ``advance(n)``: n rows were recorded there (a full block
    goes to the writer's ``_full``)."""

    def _new_block(self):
        self._block = self._layout.new_block()
        self._n = 0

    def room(self):
        block = self._block
        stride = block.shape[1]
        return block.ctypes.data + 8 * stride * self._n, len(block) - self._n, stride

    def advance(self, n):
        self._n += n
        self.rows += n
        if self._n == len(self._block):
            self._full()


class MemoryWriter(BlockWriter):
    path = None

    def __init__(self, columns, layout):
        self.columns = columns
        self._layout = layout
        self._blocks = []
        self._new_block()
        self.rows = 0

    def _full(self):
        self._blocks.append(self._layout.select(self._block, self._n))
        self._n = 0

    def close(self, ok):
        pass

    def data(self):
        parts = self._blocks + ([self._layout.select(self._block, self._n)] if self._n else [])
        return np.concatenate(parts) if parts else np.empty((0, len(self.columns)))


def partial_path(output) -> Path:
    """Where a failed or interrupted run keeps its rows: ``<stem>.partial<suffix>``."""
    final = Path(output)
    return final.with_name(f"{final.stem}.partial{final.suffix or '.csv'}")


class CsvWriter(BlockWriter):
    """fmpy-compatible CSV ("quoted","names" header, shortest round-trip values), written incrementally.

    Rows go, a block at a time, to an exclusive temporary file beside the output
    (ftlm_io.atomic.RecordFile: under the output's lock; a failed write, e.g. disk full,
    is cut back to the last complete row). On success the file is renamed to the
    output name (atomic); on failure it is renamed to ``<stem>.partial<suffix>`` (if
    it has at least one row) and the previous output, if any, is left untouched.

    Formatting the floats is the expensive part of recording: a full block is formatted
    by pyarrow (ftlm_cosim.result_rows) on one helper thread while the loop steps on; the
    formatted blocks are written here, in order, by the thread that steps (so the file is
    only ever touched by it). At most ``MAX_PENDING`` blocks wait for formatting (0.5 MB
    each at 63 columns): a loop faster than the formatter waits for it instead of filling
    the memory. pyarrow's first cast in a process sets up its kernels (~10 ms): the
    formatter thread does that first, while the loop fills the queue.
    """

    MAX_PENDING = 8
    # one formatter thread: two did not run faster on 2 cores (measured with the compiled loop,
    # docs/performance.md): the stepping thread and the formatter already fill both
    FORMATTERS = 1

    def __init__(self, path, columns, layout, inputs=()):
        from concurrent.futures import ThreadPoolExecutor

        from ftlm_io.atomic import RecordFile
        from .result_rows import csv_header

        self.final = Path(path)
        self.partial = partial_path(self.final)
        self._file = RecordFile(self.final, inputs=inputs, what="result CSV", partial=self.partial)
        self._layout = layout
        self._ncol = len(columns)
        self._new_block()
        self.rows = 0
        self.path = None
        self._pending = collections.deque()   # (future of the block's bytes, its rows)
        self._broken = False                  # a write failed: the file is closed as it is
        try:
            self._file.write(csv_header(columns), records=0)
        except BaseException:
            self._file.discard()
            raise
        self._formatter = ThreadPoolExecutor(max_workers=self.FORMATTERS, thread_name_prefix="ftlm-csv")
        from .result_rows import warm_up

        self._formatter.submit(warm_up)

    def _full(self):
        self._hand_off()
        self._write_formatted(wait=len(self._pending) > self.MAX_PENDING)

    def _hand_off(self):
        if self._n:
            from .result_rows import format_csv_rows

            block, n = self._block, self._n
            self._new_block()
            future = self._formatter.submit(lambda: format_csv_rows(self._layout.select_columns(block, n)))
            self._pending.append((future, n))

    def _write_formatted(self, wait=False, everything=False):
        """Write the formatted blocks at the head of the queue, in order; ``wait``: at least one."""
        pending = self._pending
        while pending and (everything or wait or pending[0][0].done()):
            future, n = pending.popleft()
            try:
                self._file.write(future.result(), records=n)
            except BaseException:
                # the file ends with the last complete block (RecordFile cut it back): nothing
                # after it may be written, or the rows would have a gap
                self._broken = True
                pending.clear()
                raise
            wait = False

    def _flush(self):
        if self._broken:
            return
        self._hand_off()
        self._write_formatted(everything=True)

    def close(self, ok):
        try:
            self._flush()
        except BaseException:
            ok = False
            self.path = self._file.keep_partial()
            raise
        finally:
            self._formatter.shutdown(wait=True, cancel_futures=True)
        if ok:
            self.path = self._file.commit()
        else:
            self.path = self._file.keep_partial()
        self.rows = self._file.records


class RecordSink:
    """A write-only file object over a RecordFile, for pyarrow's ParquetWriter."""

    closed = False

    def __init__(self, record_file):
        self._file = record_file
        self._position = 0

    def write(self, data):
        data = bytes(data)
        self._file.write(data, records=0)
        self._position += len(data)
        return len(data)

    def tell(self):
        return self._position

    def flush(self):
        pass

    def close(self):
        self.closed = True


class ParquetWriter(BlockWriter):
    """The same columns as the CSV (float64, the CSV's names) in a Parquet file (pyarrow).

    Binary doubles: nothing to format, exact by construction, about a third of the CSV's
    size. Row groups of ``ROW_GROUP_ROWS`` rows, through the same RecordFile as the CSV
    (temporary file under the output's lock, renamed on success); on failure the Parquet
    footer is written first, so the partial file holds the rows so far and is readable.
    """

    ROW_GROUP_ROWS = 65536

    def __init__(self, path, columns, layout, inputs=()):
        import pyarrow as pa
        import pyarrow.parquet as pq

        from ftlm_io.atomic import RecordFile

        self.final = Path(path)
        self.partial = partial_path(self.final)
        self._file = RecordFile(self.final, inputs=inputs, what="result Parquet file", partial=self.partial)
        self._layout = layout
        self._names = list(columns)
        try:
            schema = pa.schema([(c, pa.float64()) for c in self._names])
            self._w = pq.ParquetWriter(RecordSink(self._file), schema, compression="snappy", use_dictionary=False)
        except BaseException:
            self._file.discard()
            raise
        self._tables = []
        self._queued = 0
        self._new_block()
        self.rows = 0
        self.path = None

    def _full(self):
        self._take_block()
        if self._queued >= self.ROW_GROUP_ROWS:
            self._write_group()

    def _take_block(self):
        if self._n:
            from .result_rows import arrow_table

            self._tables.append(arrow_table(self._layout.select_columns(self._block, self._n), self._names))
            self._queued += self._n
            self._n = 0

    def _write_group(self):
        import pyarrow as pa

        if self._tables:
            self._w.write_table(pa.concat_tables(self._tables), row_group_size=max(self._queued, 1))
            self._file.records += self._queued   # complete rows in the file (its footer comes at close)
            self._tables, self._queued = [], 0

    def close(self, ok):
        try:
            self._take_block()
            self._write_group()
            self._w.close()
        except BaseException:
            self.path = self._file.keep_partial()
            raise
        if ok:
            self.path = self._file.commit()
        else:
            self.path = self._file.keep_partial()
        self.rows = self._file.records


def result_writer(output, columns, layout, inputs=()):
    """The writer for ``output``: Parquet for a ``.parquet`` name, else fmpy's CSV."""
    if Path(output).suffix.lower() == ".parquet":
        return ParquetWriter(output, columns, layout, inputs)
    return CsvWriter(output, columns, layout, inputs)
