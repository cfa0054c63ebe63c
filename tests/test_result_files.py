"""Result files: fmpy's CSV format with exact floats, formatted by the compiled formatter on a
thread, and the same columns in Parquet. Every value must read back as the same double.
"""
from __future__ import annotations

import numpy as np
import pytest
from fmpy.util import read_csv

from ftlm_cosim.master import Simulation
from ftlm_cosim.result_rows import csv_header, format_csv_rows
from ssp_fixtures import chain_files, chain_ssd, make_ssp, ssv, test_fmus  # noqa: F401


def chain(tmp_path, fmus):
    binding = '<ssd:ParameterBindings><ssd:ParameterBinding source="resources/p.ssv"/></ssd:ParameterBindings>'
    files = chain_files(fmus, **{"resources/p.ssv": ssv("p", {"ramp.a": 1.0 / 3.0, "ramp.b": -0.0, "gain.k": 0.1})})
    return make_ssp(tmp_path / "chain.ssp", chain_ssd(system_binding=binding), files)


def _bits(a):
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def _awkward_doubles(rng, n):
    """Random bit patterns (every exponent, both signs) and the values that trip formatters."""
    bits = rng.integers(0, 2 ** 64, n, dtype=np.uint64, endpoint=False)
    values = bits.view(np.float64).copy()
    special = np.array([0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308,
                        1.7976931348623157e308, -1.7976931348623157e308, 0.1, 1.0 / 3.0, 1e-7, 1e-5, 1e16,
                        1e21, 1e22, 123456789012345678.0, 9007199254740993.0, 0.30000000000000004, 1.0, -1.0,
                        np.inf, -np.inf, np.nan])
    values[:len(special)] = special
    return values


def _shortest_digits(text):
    """The significant digits of a decimal literal (sign, point, exponent and padding zeros removed)."""
    mantissa = text.lower().lstrip("-").partition("e")[0].replace(".", "")
    return mantissa.strip("0") or "0"


def test_every_value_reads_back_as_the_same_double_with_the_shortest_digits():
    rng = np.random.default_rng(17)
    values = _awkward_doubles(rng, 6000)
    rows = values.reshape(1000, 6)
    text = bytes(format_csv_rows(np.ascontiguousarray(rows.T))).decode("ascii")
    lines = text.split("\n")
    assert lines[-1] == "" and len(lines) == 1001            # one line per row, each ended by \n
    parsed = np.array([[float(x) for x in line.split(",")] for line in lines[:-1]])
    nan = np.isnan(rows)
    assert np.array_equal(np.isnan(parsed), nan)
    assert np.array_equal(_bits(parsed)[~nan], _bits(rows)[~nan])   # -0.0, subnormals, extremes: bit for bit
    # the digits are those of Python's repr (the shortest text that reads back), as fmpy writes
    for line, row in zip(lines[:-1], rows):
        for literal, v in zip(line.split(","), row):
            if np.isfinite(v):
                assert _shortest_digits(literal) == _shortest_digits(repr(float(v))), (literal, repr(float(v)))
            else:
                assert literal == repr(float(v))                   # nan, inf, -inf


def test_repeated_columns_are_formatted_once_and_written_each_time():
    a = np.array([0.1, -0.0, 0.0, 3.0])
    b = np.array([0.0, 0.0, -0.0, 3.0])                     # differs from a only in the signs of zero
    c = np.array([1e-7, 2.5, np.inf, -1.0])
    text = bytes(format_csv_rows(np.array([a, b, a, c, b, c, c]))).decode()
    assert text == ("0.1,0,0.1,1e-7,0,1e-7,1e-7\n-0,0,-0,2.5,0,2.5,2.5\n"
                    "0,-0,0,inf,-0,inf,inf\n3,3,3,-1,3,-1,-1\n")
    assert format_csv_rows(np.empty((3, 0))) == b""


def test_blocks_with_interleaved_repeats_read_back_bit_for_bit():
    rng = np.random.default_rng(3)
    distinct = _awkward_doubles(rng, 9 * 50).reshape(9, 50)
    order = rng.integers(0, 9, 40)                           # 40 columns, repeats anywhere
    columns = distinct[order]
    lines = bytes(format_csv_rows(columns)).decode().splitlines()
    parsed = np.array([[float(x) for x in line.split(",")] for line in lines]).T
    nan = np.isnan(columns)
    assert np.array_equal(np.isnan(parsed), nan)
    assert np.array_equal(_bits(parsed)[~nan], _bits(columns)[~nan])


def test_csv_header_is_fmpy_style():
    assert csv_header(["time", "plant.theta1"]) == b'"time","plant.theta1"\n'


@pytest.mark.parametrize("flush_rows", [7, 1000])
def test_csv_and_parquet_hold_the_in_memory_result_bit_for_bit(tmp_path, test_fmus, flush_rows):
    pq = pytest.importorskip("pyarrow.parquet")
    ssp = chain(tmp_path, test_fmus)
    with Simulation(ssp) as sim:
        memory = sim.run(stop_time=1.0, step_size=0.001)
        csv = sim.run(stop_time=1.0, step_size=0.001, output=tmp_path / "r.csv", flush_rows=flush_rows)
        par = sim.run(stop_time=1.0, step_size=0.001, output=tmp_path / "r.parquet", flush_rows=flush_rows)
    assert csv.output == tmp_path / "r.csv" and par.output == tmp_path / "r.parquet"
    assert csv.rows == par.rows == memory.rows == 1001
    # the CSV: fmpy's header, read back by fmpy, every value the same double
    assert (tmp_path / "r.csv").read_bytes().startswith(csv_header(memory.columns))
    back = read_csv(tmp_path / "r.csv")
    assert list(back.dtype.names) == memory.columns
    for j, name in enumerate(memory.columns):
        assert np.array_equal(_bits(back[name]), _bits(memory.data[:, j])), name
    # Parquet: the same names in the same order, float64, the same doubles
    table = pq.read_table(tmp_path / "r.parquet")
    assert table.column_names == memory.columns
    for j, name in enumerate(memory.columns):
        assert str(table.schema.field(name).type) == "double"
        assert np.array_equal(_bits(table.column(name).to_numpy()), _bits(memory.data[:, j])), name
    assert not list(tmp_path.glob("*partial*"))


def test_failed_parquet_run_keeps_a_readable_partial_file(tmp_path, test_fmus):
    pq = pytest.importorskip("pyarrow.parquet")
    with Simulation(chain(tmp_path, test_fmus)) as sim:
        from ftlm_cosim.stepping import FMI2_DO_STEP

        comp = sim._by_name["integ"]
        real = comp.do_step

        def failing(c, t, h, flag):
            return 3 if t >= 0.5 - 1e-9 else real(c, t, h, flag)
        comp.do_step = FMI2_DO_STEP(failing)   # a C callback: the compiled loop calls it by address
        with pytest.raises(Exception, match="fmi2DoStep returned error"):
            sim.run(stop_time=1.0, step_size=0.001, output=tmp_path / "r.parquet", flush_rows=100)
    assert not (tmp_path / "r.parquet").exists()
    partial = pq.read_table(tmp_path / "r.ftlm-partial.parquet")
    assert 400 <= partial.num_rows <= 501 and partial.column_names[0] == "time"
    assert np.all(np.diff(partial.column("time").to_numpy()) > 0)
