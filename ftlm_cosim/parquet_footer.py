"""A Parquet footer cut down to its first row groups: how a failed run's Parquet file stays readable.

A Parquet file is ``PAR1``, the row groups, the footer (a Thrift FileMetaData in the compact
protocol), the footer's length (4 bytes, little-endian) and ``PAR1``. When a write fails (disk
full, file-size limit), the row groups already on disk are complete, but pyarrow's footer, the
only one it can write, also describes the row group that did not reach the disk. This module
takes that footer and keeps the description of the first ``keep`` row groups only (and their row
count in ``num_rows``), so that the file cut back after the last complete row group gets a
footer that matches it (ftlm_cosim.result_writers.ParquetWriter).

Only the two fields that change are rewritten; every other byte is copied (a field's header
bytes too: the fields stay in their order, so the compact protocol's field-id deltas hold).
Format: https://github.com/apache/parquet-format (parquet.thrift: FileMetaData, fields 3
num_rows and 4 row_groups) and the Thrift compact protocol specification.
"""
from __future__ import annotations

__all__ = ["footer_of_first_row_groups", "split_file_tail", "file_tail", "FooterError"]

MAGIC = b"PAR1"
_STOP, _BOOL_TRUE, _BOOL_FALSE, _BYTE, _I16, _I32, _I64, _DOUBLE, _BINARY, _LIST, _SET, _MAP, _STRUCT = range(13)
_NUM_ROWS, _ROW_GROUPS = 3, 4   # FileMetaData's field ids


class FooterError(ValueError):
    """The bytes are not a footer this module can read."""


def _varint(data: bytes, i: int) -> tuple[int, int]:
    value = shift = 0
    while True:
        if i >= len(data):
            raise FooterError("the footer ends inside a number")
        byte = data[i]
        i += 1
        value |= (byte & 0x7F) << shift
        if not byte & 0x80:
            return value, i
        shift += 7


def _encode_varint(value: int) -> bytes:
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


def _zigzag(value: int) -> int:
    return (value << 1) ^ (value >> 63)


def _list_header(data: bytes, i: int) -> tuple[int, int, int]:
    """(element type, element count, position after the header) of a list or set."""
    if i >= len(data):
        raise FooterError("the footer ends inside a list")
    byte = data[i]
    i += 1
    count = byte >> 4
    if count == 15:
        count, i = _varint(data, i)
    return byte & 0x0F, count, i


def _skip(data: bytes, i: int, kind: int, in_field_header: bool = True) -> int:
    """The position after one value of compact type ``kind`` starting at ``i``."""
    if kind in (_BOOL_TRUE, _BOOL_FALSE):
        return i if in_field_header else i + 1   # a field's bool is in its header; a list's is a byte
    if kind == _BYTE:
        return i + 1
    if kind in (_I16, _I32, _I64):
        return _varint(data, i)[1]
    if kind == _DOUBLE:
        return i + 8
    if kind == _BINARY:
        n, i = _varint(data, i)
        return i + n
    if kind in (_LIST, _SET):
        element, count, i = _list_header(data, i)
        for _ in range(count):
            i = _skip(data, i, element, in_field_header=False)
        return i
    if kind == _MAP:
        count, i = _varint(data, i)
        if count:
            if i >= len(data):
                raise FooterError("the footer ends inside a map")
            types = data[i]
            i += 1
            for _ in range(count):
                i = _skip(data, i, types >> 4, in_field_header=False)
                i = _skip(data, i, types & 0x0F, in_field_header=False)
        return i
    if kind == _STRUCT:
        for _, _, _, i in _fields(data, i):
            pass
        return i
    raise FooterError(f"unknown compact type {kind}")


def _fields(data: bytes, i: int):
    """Per field of the struct at ``i``: (field id, type, start of the value, end of the value);
    the last tuple's end is the position after the struct's stop byte."""
    field = 0
    while True:
        if i >= len(data):
            raise FooterError("the footer ends inside a struct")
        byte = data[i]
        i += 1
        if byte == _STOP:
            yield None, None, i, i
            return
        delta, kind = byte >> 4, byte & 0x0F
        if delta:
            field += delta
        else:
            zigzag, i = _varint(data, i)
            field = (zigzag >> 1) ^ -(zigzag & 1)
        end = _skip(data, i, kind)
        yield field, kind, i, end
        i = end


def footer_of_first_row_groups(footer: bytes, keep: int, rows: int) -> bytes:
    """``footer`` (the FileMetaData bytes, without length and magic) describing only its first
    ``keep`` row groups, with ``num_rows`` = ``rows``."""
    out = bytearray()
    position = 0
    seen = set()
    for field, kind, start, end in _fields(footer, 0):
        if field is None:
            out += footer[position:end]
            break
        out += footer[position:start]   # everything up to this value, its field header included
        if field == _NUM_ROWS and kind == _I64:
            out += _encode_varint(_zigzag(rows))
        elif field == _ROW_GROUPS and kind == _LIST:
            element, count, i = _list_header(footer, start)
            if element != _STRUCT or keep > count:
                raise FooterError(f"the footer describes {count} row groups, fewer than the {keep} to keep")
            first = i
            for _ in range(keep):
                i = _skip(footer, i, _STRUCT)
            out += bytes([keep << 4 | _STRUCT]) if keep < 15 else bytes([0xF0 | _STRUCT]) + _encode_varint(keep)
            out += footer[first:i]
        else:
            out += footer[start:end]
        seen.add(field)
        position = end
    if not {_NUM_ROWS, _ROW_GROUPS} <= seen:
        raise FooterError("the footer has no num_rows or no row_groups")
    return bytes(out)


def split_file_tail(tail: bytes) -> bytes:
    """The footer from the end of a Parquet file (``... footer, length, PAR1``)."""
    if len(tail) < 8 or tail[-4:] != MAGIC:
        raise FooterError("not the end of a Parquet file")
    length = int.from_bytes(tail[-8:-4], "little")
    if length > len(tail) - 8:
        raise FooterError("the footer's length is longer than the bytes given")
    return tail[-8 - length:-8]


def file_tail(footer: bytes) -> bytes:
    """What follows the last row group: the footer, its length and the magic."""
    return footer + len(footer).to_bytes(4, "little") + MAGIC
