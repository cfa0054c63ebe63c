"""Validation of SSD / SSV files against the official SSP 1.0 XSDs shipped with fmpy.

Untrusted XML is parsed with :func:`parse_xml` (no entity resolution, no DTD
loading, no network access, no huge trees) and validated by :func:`validate`, both in
bounded time and memory and interruptible by Ctrl-C or SIGTERM:

* a document over :data:`MAX_XML_BYTES` is refused before it is parsed;
* the document is fed to libxml2 in pieces of at most a line (and at most 64 KiB), so
  control returns to Python, where signals are handled, between pieces;
* the schema is checked while parsing (libxml2's streaming validator, linear in the
  document) and validation stops at the first violation. lxml's ``XMLSchema.validate`` on
  a tree computes the path of every violating element, which walks its preceding
  siblings: quadratic in the number of violations (45,000 bad parameters took 51 s).
"""

from __future__ import annotations

import functools
import os
import threading
from pathlib import Path
from typing import Union

from lxml import etree

from ftlm_io.errors import FtlmError

__all__ = ["NS", "MAX_XML_BYTES", "parse_xml", "validate", "validate_ssd", "validate_ssv", "schema_dir"]

#: the largest XML document (SSD, SSV, modelDescription.xml) we parse, in bytes
MAX_XML_BYTES = 64 * 1024 * 1024
_PIECE = 64 * 1024   # bytes fed to libxml2 at most at once (a line is fed alone)

NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "ssm": "http://ssp-standard.org/SSP1/SystemStructureParameterMapping",
    "ssb": "http://ssp-standard.org/SSP1/SystemStructureSignalDictionary",
}

_SCHEMAS = {
    "ssd": "SystemStructureDescription.xsd",
    "ssv": "SystemStructureParameterValues.xsd",
    "ssm": "SystemStructureParameterMapping.xsd",
    "ssb": "SystemStructureSignalDictionary.xsd",
}

Source = Union[bytes, str, os.PathLike]


def schema_dir() -> Path:
    import fmpy.ssp  # the official SSP 1.0 schemas ship with fmpy

    return Path(fmpy.ssp.__file__).parent / "schema"


def _parser(schema: etree.XMLSchema | None = None) -> etree.XMLParser:
    return etree.XMLParser(
        schema=schema,
        resolve_entities=False,
        no_network=True,
        load_dtd=False,
        dtd_validation=False,
        huge_tree=False,
        remove_blank_text=False,
    )


def _syntax_error(name: str, data: bytes, e) -> FtlmError:
    # libxml2 may stop at a DOCTYPE's entities (e.g. "billion laughs": maximum entity
    # amplification exceeded) before we could look at the DOCTYPE: say why it is refused
    if b"<!DOCTYPE" in data or b"<!ENTITY" in data:
        return FtlmError(f"{name}: DOCTYPE declarations are not allowed in SSP files ({e})")
    return FtlmError(f"{name}: not well-formed XML: {e}")


def _read(source: Source, what: str | None) -> tuple[str, bytes]:
    """(name for messages, the document's bytes), refusing a document over MAX_XML_BYTES unread."""
    if isinstance(source, (bytes, bytearray)):
        name, data = what or "<bytes>", bytes(source)
    else:
        name = what or os.fsdecode(source)
        try:
            with open(source, "rb") as f:
                size = os.fstat(f.fileno()).st_size
                if size > MAX_XML_BYTES:
                    raise FtlmError(f"{name}: {size} bytes, more than the {MAX_XML_BYTES} bytes an SSP XML "
                                    "document may have: not parsed")
                data = f.read(MAX_XML_BYTES + 1)
        except OSError as e:
            raise FtlmError(f"{name}: cannot read: {e.strerror or e}") from None
    if len(data) > MAX_XML_BYTES:
        raise FtlmError(f"{name}: {len(data)} bytes, more than the {MAX_XML_BYTES} bytes an SSP XML document "
                        "may have: not parsed")
    return name, data


def _pieces(data: bytes):
    """(line number at the end of the piece, piece): every line alone, long lines in 64 KiB parts."""
    line = 1
    for text in data.splitlines(keepends=True):
        for start in range(0, len(text), _PIECE):
            yield line, text[start:start + _PIECE]
        line += 1


def _feed(parser: etree.XMLParser, data: bytes, stop=None):
    """Parse ``data`` in pieces of 64 KiB (Python handles signals between pieces); with
    ``stop(line)``, a line at a time, checked after every piece: parsing ends early when it
    returns True. The root, or None when stopped."""
    if stop is None:
        for start in range(0, len(data), _PIECE):
            parser.feed(data[start:start + _PIECE])
    else:
        for line, piece in _pieces(data):
            parser.feed(piece)
            if stop(line):
                return None
    if not data:
        parser.feed(b"")
    return parser.close()


def parse_xml(source: Source, what: str | None = None) -> etree._ElementTree:
    """Parse XML from bytes or a path with a hardened parser; FtlmError on failure."""
    name, data = _read(source, what)
    try:
        tree = _feed(_parser(), data).getroottree()
    except (etree.XMLSyntaxError, ValueError) as e:   # ValueError: e.g. an encoding declaration lxml refuses
        raise _syntax_error(name, data, e) from None
    if tree.docinfo.doctype:
        raise FtlmError(f"{name}: DOCTYPE declarations are not allowed in SSP files")
    return tree


class _FirstViolation(etree.PyErrorLog):
    """The first schema violation libxml2 reports, as it is reported.

    A parser's own error log can be read only when parsing has ended; the thread's global
    log (which lxml also gives every message) receives them at once. Installed once per
    thread; it ignores messages unless armed, and keeps only the first."""

    def __init__(self):
        super().__init__()
        self.armed = False
        self.first = None

    def receive(self, entry):
        if self.armed and self.first is None and entry.domain == etree.ErrorDomains.SCHEMASV:
            self.first = entry


_LOGS = threading.local()


def _violation_log() -> _FirstViolation:
    log = getattr(_LOGS, "log", None)
    if log is None:
        log = _LOGS.log = _FirstViolation()
        etree.use_global_python_log(log)
    return log


@functools.lru_cache(maxsize=None)
def _schema(kind: str) -> etree.XMLSchema:
    path = schema_dir() / _SCHEMAS[kind]
    # the XSDs are trusted local files; imports are resolved relative to them
    return etree.XMLSchema(etree.parse(str(path)))


def validate(source: Source | etree._ElementTree | etree._Element, kind: str, what: str | None = None):
    """Validate an SSD ('ssd'), SSV ('ssv'), SSM or SSB document; return the parsed tree.

    Raises FtlmError with the first schema violation (line and message); stops there.
    A tree or element is validated as its serialisation (lines are the serialisation's).
    """
    if kind not in _SCHEMAS:
        raise ValueError(f"unknown SSP file kind {kind!r}")
    if isinstance(source, (etree._ElementTree, etree._Element)):
        name = what or "<tree>"
        data = etree.tostring(source)
        tree = source if isinstance(source, etree._ElementTree) else source.getroottree()
    else:
        name, data = _read(source, what)
        tree = parse_xml(data, name)   # well-formed, no DOCTYPE, before the schema looks at it
    log = _violation_log()
    log.first, log.armed = None, True
    where = [1]

    def stop(line):
        where[0] = line
        return log.first is not None

    refused = None
    try:
        _feed(_parser(_schema(kind)), data, stop)
    except etree.XMLSyntaxError as e:   # the document parsed above: this is the schema's refusal
        refused = e
    finally:
        log.armed = False
    first, log.first = log.first, None
    if first is not None:
        raise FtlmError(f"{name}: line {where[0]}: schema violation ({_SCHEMAS[kind]}): {first.message}")
    if refused is not None:
        raise FtlmError(f"{name}: schema violation ({_SCHEMAS[kind]}): {refused}")
    return tree


def validate_ssd(source, what=None):
    return validate(source, "ssd", what)


def validate_ssv(source, what=None):
    return validate(source, "ssv", what)
