"""Where the master's rows go: fmpy's CSV, Parquet, or memory (ftlm_cosim.master records them).

The compiled loop (ftlm_cosim/stepping.c) records each row, the state vector X = [time, Y, U],
straight into the current block of a writer (:class:`BlockWriter`: ``room()`` says where,
``advance(n)`` that n rows are there); a full block goes to the writer, which selects the
output columns (:class:`RowLayout`) and keeps, formats or encodes them:

* :class:`MemoryWriter`: the rows as one array (``Simulation.run()`` without an output);
* :class:`CsvWriter`: fmpy's CSV, formatted on a helper thread (ftlm_cosim.result_rows, compiled);
* :class:`ParquetWriter`: float64 columns in Parquet row groups (pyarrow, the parquet extra).

Files go through ftlm_io.atomic.RecordFile (exclusive temporary file under the output's lock,
renamed on success; on failure kept as ``<stem>.ftlm-partial<suffix>``, see :func:`partial_path`).
"""
from __future__ import annotations

import collections
import contextlib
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
    """Where a failed or interrupted run keeps its rows: ``<stem>.ftlm-partial<suffix>``, a
    name no result may have (ftlm_io.atomic.partial_path)."""
    from ftlm_io.atomic import partial_path as beside_final

    return beside_final(output)


class CsvWriter(BlockWriter):
    """fmpy-compatible CSV ("quoted","names" header, shortest round-trip values), written incrementally.

    Rows go, a block at a time, to an exclusive temporary file beside the output
    (ftlm_io.atomic.RecordFile: under the output's lock; a failed write, e.g. disk full,
    is cut back to the last complete row). On success the file is renamed to the
    output name (atomic); on failure it is renamed to ``<stem>.ftlm-partial<suffix>`` (if
    it has at least one row) and the previous output, if any, is left untouched.

    Formatting the floats is the expensive part of recording: a full block is formatted
    by the compiled formatter (ftlm_cosim.result_rows, without the GIL) on one helper thread
    while the loop steps on; the formatted blocks are written here, in order, by the thread
    that steps (so the file is only ever touched by it). At most ``MAX_PENDING`` blocks wait
    for formatting (0.5 MB each at 63 columns): a loop faster than the formatter waits for it
    instead of filling the memory. The formatter thread first sets up the library's prototypes,
    while the loop fills the queue.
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
        self._column_at = np.asarray(layout.col_index, dtype=np.int64)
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
            from .result_rows import format_block_rows

            block, n = self._block, self._n
            self._new_block()
            # the formatter reads the output columns where the loop recorded them (no selected copy)
            self._pending.append((self._formatter.submit(format_block_rows, block, n, self._column_at), n))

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
    """A write-only file object for pyarrow's ParquetWriter: the bytes pyarrow writes wait here
    until :meth:`commit` hands them to the RecordFile in one write, so the file only ever grows
    by whole row groups (a failed write is cut back to the last one, ftlm_io.atomic.RecordFile).
    pyarrow never sees a failed write (it would go on with a closed stream); the writer does."""

    closed = False

    def __init__(self, record_file):
        self._file = record_file
        self._position = 0
        self._waiting = bytearray()
        self.ends = []   # the file size after each committed piece (magic, then each row group)

    def write(self, data):
        self._waiting += data
        self._position += len(data)
        return len(data)

    def tell(self):
        return self._position

    def flush(self):
        pass

    def close(self):
        self.closed = True

    def take(self) -> bytes:
        """The bytes written since the last commit (they are dropped here)."""
        data, self._waiting = bytes(self._waiting), bytearray()
        return data

    def commit(self, records: int) -> None:
        """Write the waiting bytes to the file as ``records`` rows; FtlmError naming the file."""
        self._file.write(self.take(), records=records)
        self.ends.append(self._file.size)


def _cut_back(record_file, size: int, records: int) -> None:
    """Shorten the RecordFile's temporary file to ``size`` bytes holding ``records`` rows.

    RecordFile (ftlm_io.atomic) only cuts back its last write; a Parquet footer that does not fit
    after the last complete row group needs the one before it, hence this reach into its file
    descriptor (what RecordFile.write does itself on a failed write; the offset is moved back
    too, or the next write would leave a hole of zeros)."""
    import os

    os.ftruncate(record_file._fd, size)
    os.lseek(record_file._fd, size, os.SEEK_SET)
    record_file.size, record_file.records = size, records


class ParquetWriter(BlockWriter):
    """The same columns as the CSV (float64, the CSV's names) in a Parquet file (pyarrow: the
    parquet extra; without it, one FtlmError line naming it, before any file is created).

    Binary doubles: nothing to format, exact by construction, about a third of the CSV's
    size. Row groups of ``ROW_GROUP_ROWS`` rows, through the same RecordFile as the CSV
    (temporary file under the output's lock, renamed on success), each in one write.

    A failed or interrupted run keeps a valid Parquet file with every complete row group:
    pyarrow's footer is closed into memory and cut to the row groups on disk
    (ftlm_cosim.parquet_footer); when a write failed (disk full, file-size limit) and that
    footer does not fit either, the last row groups are dropped until it does.
    """

    ROW_GROUP_ROWS = 65536

    def __init__(self, path, columns, layout, inputs=()):
        from ftlm_io.atomic import RecordFile
        from ftlm_io.extras import require

        what = f"the Parquet result {path}"
        pa = require("pyarrow", "parquet", what)
        pq = require("pyarrow.parquet", "parquet", what)
        self.final = Path(path)
        self.partial = partial_path(self.final)
        self._file = RecordFile(self.final, inputs=inputs, what="result Parquet file", partial=self.partial)
        self._layout = layout
        self._names = list(columns)
        try:
            schema = pa.schema([(c, pa.float64()) for c in self._names])
            self._sink = RecordSink(self._file)
            # no page index: it would lie between the row groups and the footer, where a cut-back
            # footer could not refer to it
            self._w = pq.ParquetWriter(self._sink, schema, compression="snappy", use_dictionary=False,
                                       write_page_index=False)
            self._sink.commit(0)   # the leading magic
        except BaseException:
            self._file.discard()
            raise
        self._group_rows = []   # rows of each row group on disk
        self._tail = None       # pyarrow's footer, length and magic, once closed
        self._failed = False    # a write failed: nothing more goes to the file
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

        if self._tables and not self._failed:
            rows = self._queued
            self._w.write_table(pa.concat_tables(self._tables), row_group_size=max(rows, 1))
            self._tables, self._queued = [], 0
            try:
                self._sink.commit(rows)
            except BaseException:
                self._failed = True
                raise
            self._group_rows.append(rows)

    def _footer(self) -> bytes:
        """pyarrow's footer (of every row group it was given), closed into the sink, not written."""
        from .parquet_footer import split_file_tail

        if self._tail is None:
            self._sink.take()   # a row group that did not reach the file
            self._w.close()
            self._tail = self._sink.take()
        return split_file_tail(self._tail)

    def _keep_readable(self) -> None:
        """Give the row groups on disk a footer of their own (dropping the last ones while it
        does not fit); with none left the file holds no row, and keep_partial removes it."""
        from ftlm_io.errors import FtlmError

        from .parquet_footer import file_tail, footer_of_first_row_groups

        footer = self._footer()
        keep = len(self._group_rows)
        while keep > 0:
            rows = sum(self._group_rows[:keep])
            _cut_back(self._file, self._sink.ends[keep], rows)
            try:
                self._file.write(file_tail(footer_of_first_row_groups(footer, keep, rows)), records=0)
                return
            except FtlmError:
                keep -= 1
        _cut_back(self._file, self._sink.ends[0], 0)

    def close(self, ok):
        if not self._failed:
            try:
                self._take_block()
                self._write_group()
                self._footer()   # every row group is on disk: pyarrow's footer is the file's
                self._file.write(self._tail, records=0)
            except BaseException:
                self._failed = True
                self._keep_partial()
                raise
        if self._failed:   # a write failed (raised when it did) or the footer could not be written
            self._keep_partial()
            return
        self.path = self._file.commit() if ok else self._file.keep_partial()
        self.rows = self._file.records

    def _keep_partial(self):
        if self.path is not None:   # kept already
            return
        try:
            self._keep_readable()
        except Exception:   # no readable file can be made: none is kept (the write's error says why)
            with contextlib.suppress(Exception):
                _cut_back(self._file, 0, 0)
        self.path = self._file.keep_partial()
        self.rows = self._file.records


def result_writer(output, columns, layout, inputs=()):
    """The writer for ``output``: Parquet for a ``.parquet`` name, else fmpy's CSV."""
    if Path(output).suffix.lower() == ".parquet":
        return ParquetWriter(output, columns, layout, inputs)
    return CsvWriter(output, columns, layout, inputs)
