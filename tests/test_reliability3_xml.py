"""Untrusted XML in bounded time and memory, interruptible; no silent pick between duplicates
(docs/reliability.md, section 7)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from ftlm_io.errors import FtlmError
from ssp.package import read_ssv
from ssp.schema import MAX_XML_BYTES, validate
from ssp_fixtures import NSDECL

HEAD = (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet {NSDECL} version="1.0" name="x">'
        "<ssv:Parameters>\n").encode()
TAIL = b"</ssv:Parameters></ssv:ParameterSet>\n"


def ssv_lines(values) -> bytes:
    """One parameter per line (line 3 is the first parameter's)."""
    return HEAD + b"".join(b'<ssv:Parameter name="p%d"><ssv:Real value="%s"/></ssv:Parameter>\n' % (i, v)
                           for i, v in enumerate(values)) + TAIL


def test_many_schema_violations_are_refused_at_the_first_in_linear_time(tmp_path):
    # lxml's tree validation computes each violating element's path (a walk over its
    # preceding siblings): 45,000 bad values took 51 s; validation now stops at the first
    path = tmp_path / "bad.ssv"
    path.write_bytes(ssv_lines([b"fast"] * 45000))
    started = time.perf_counter()
    with pytest.raises(FtlmError, match=r"bad.ssv: line 3: schema violation .*'fast' is not a valid value"):
        read_ssv(path)
    assert time.perf_counter() - started < 10.0


def test_the_line_of_the_first_violation_is_exact_deep_in_a_long_file(tmp_path):
    values = [b"1.0"] * 20000
    values[12345] = b"slow"
    path = tmp_path / "one.ssv"
    path.write_bytes(ssv_lines(values))
    with pytest.raises(FtlmError, match=r"one.ssv: line 12348: schema violation .*'slow'"):
        read_ssv(path)
    values[12345] = b"2.5"
    path.write_bytes(ssv_lines(values))
    assert len(read_ssv(path).parameters) == 20000   # and a valid one still reads whole


def test_xml_over_the_size_limit_is_refused_before_it_is_parsed(tmp_path):
    path = tmp_path / "huge.ssv"
    with open(path, "wb") as f:   # sparse: no disk used, and never read
        f.write(HEAD)
        f.truncate(MAX_XML_BYTES + 1)
    started = time.perf_counter()
    with pytest.raises(FtlmError, match=rf"huge.ssv: {MAX_XML_BYTES + 1} bytes, more than the {MAX_XML_BYTES} "
                                        "bytes an SSP XML document may have: not parsed"):
        read_ssv(path)
    assert time.perf_counter() - started < 2.0
    with pytest.raises(FtlmError, match="more than the"):
        validate(b" " * (MAX_XML_BYTES + 1), "ssd", "big.ssd")


def test_validation_is_interruptible(tmp_path):
    # ftlm turns SIGINT/SIGTERM into Python exceptions, which run only between C calls:
    # one lxml validation of this file used to hold the process for about a minute
    path = tmp_path / "bad.ssv"
    path.write_bytes(ssv_lines([b"fast"] * 45000))
    script = textwrap.dedent(f"""
        import sys
        from ftlm_io.errors import FtlmError
        from ftlm_io.signals import terminate_as_interrupt
        from ssp.package import read_ssv
        terminate_as_interrupt()
        print("ready", flush=True)
        try:
            while True:
                try:
                    read_ssv({str(path)!r})
                except FtlmError:
                    pass
        except KeyboardInterrupt:
            print("interrupted", flush=True)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True,
                            cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        for signum in (signal.SIGTERM,):
            proc.send_signal(signum)
        sent = time.perf_counter()
        out, _ = proc.communicate(timeout=30)
        assert "interrupted" in out
        assert time.perf_counter() - sent < 5.0
    finally:
        proc.kill()
        proc.wait()


def test_a_parameter_given_twice_in_an_ssv_is_refused_naming_both_lines(tmp_path):
    path = tmp_path / "twice.ssv"
    path.write_bytes(HEAD + b'<ssv:Parameter name="gain.k"><ssv:Real value="1.0"/></ssv:Parameter>\n'
                     b'<ssv:Parameter name="other"><ssv:Real value="3.0"/></ssv:Parameter>\n'
                     b'<ssv:Parameter name="gain.k"><ssv:Real value="2.0"/></ssv:Parameter>\n' + TAIL)
    with pytest.raises(FtlmError, match=r"twice.ssv: parameter gain.k is given twice \(lines 3 and 5\)"):
        read_ssv(path)
