"""ftlm_controller.ieee_math and ftlm_native/common/ieee_math.h: one exp, log1p and cbrt, the same
bits in Python, numpy and C, faithfully rounded."""
import ast
import ctypes
import math
import re
import shutil
import subprocess
from decimal import Decimal, getcontext
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from ftlm_controller import ieee_math
from ftlm_controller.ieee_math import bind_exp, cbrt, cbrt_array, exp, exp_array, log1p, log1p_array

ROOT = Path(__file__).resolve().parent.parent
HEADER = ROOT / "ftlm_native" / "common" / "ieee_math.h"
MODULE = ROOT / "ftlm_controller" / "ieee_math.py"
C_SOURCE = """#include "ieee_math.h"
void exp_n(const double *x, double *y, long n) { long i; for (i = 0; i < n; i++) y[i] = ftlm_exp(x[i]); }
void log1p_n(const double *x, double *y, long n) { long i; for (i = 0; i < n; i++) y[i] = ftlm_log1p(x[i]); }
void cbrt_n(const double *x, double *y, long n) { long i; for (i = 0; i < n; i++) y[i] = ftlm_cbrt(x[i]); }
"""
INF, NAN = math.inf, math.nan
SPECIAL = [0.0, -0.0, INF, -INF, NAN, -NAN, 5e-324, -5e-324, 2.2250738585072014e-308, -2.2250738585072014e-308,
           2.225073858507201e-308, 1.7976931348623157e308, -1.7976931348623157e308, 1.0, -1.0, 0.5, 2.0,
           float.fromhex("0x1p-1074"), float.fromhex("0x1p-54"), -float.fromhex("0x1p-54"),
           float.fromhex("0x1p-1022"), float.fromhex("0x1.fffffffffffffp-1"), -float.fromhex("0x1.fffffffffffffp-1")]
SIGNALLING_NAN = np.array([0x7FF4000000000001, 0xFFF0000000000123], dtype=np.uint64).view(np.float64)


def _neighbours(values, width):
    """``width`` consecutive doubles either side of each value (by bits, positive values)."""
    b = np.asarray(values, dtype=np.float64).view(np.int64)
    return (b[:, None] + np.arange(-width, width + 1)[None, :]).reshape(-1).view(np.float64)


def _arguments(name):
    """About 10^6 arguments per function: the ranges the law uses, densely, the whole range,
    random bit patterns (every exponent, NaNs with payloads, subnormals) and the edges."""
    rng = np.random.default_rng({"exp": 11, "log1p": 12, "cbrt": 13}[name])
    bits = rng.integers(0, 2 ** 64, 100_000, dtype=np.uint64).view(np.float64)
    if name == "exp":
        # the Gaussians' exponents (eq. 10) are in [-large, 0]; K = round(128 x/ln 2) changes
        # at (K + 1/2) ln 2/128, k at multiples of 128: their neighbourhoods, underflow, overflow
        switches = (np.arange(-200, 201) + 0.5) * (math.log(2) / 128)
        edges = [-745.1332191019411, -745.1332191019412, -708.3964185322641, -708.3964185322642,
                 709.782712893384, 709.7827128933841, -746.0, 710.0, -1e-300, 1e-300]
        parts = [rng.uniform(-40.0, 0.0, 470_000), -np.exp(rng.uniform(-40, 7, 200_000)),
                 rng.uniform(-750.0, 712.0, 150_000), _neighbours(switches, 100),
                 _neighbours(np.abs(edges), 200), -_neighbours(np.abs(edges), 200)]
    elif name == "log1p":
        # the barrier: log1p(-u), u = f1^2/k_b^2 in [1e-4, 1)
        parts = [-rng.uniform(1e-4, 1.0, 500_000), -np.exp(rng.uniform(-60, 0, 150_000)),
                 np.exp(rng.uniform(-60, 709, 150_000)), rng.uniform(-0.3, 0.42, 100_000),
                 _neighbours([0.41421356237309503, 1 - 0.7071067811865476, 1.0, 2.0 ** -53], 500),
                 -_neighbours([0.29289321881345254, 1.0, 0.5, 2.0 ** -53], 500)]
    else:
        # the adaptation step: cbrt(q/2 + sqrt(q^2/4 + p^3/27)) > 0
        parts = [np.exp(rng.uniform(-60, 60, 500_000)), np.exp(rng.uniform(-745, 709, 150_000)),
                 -np.exp(rng.uniform(-745, 709, 150_000)), rng.uniform(0.0, 8.0, 100_000),
                 _neighbours([1.0, 2.0, 4.0, 8.0, 2.0 ** -1022, 2.0 ** 300], 500)]
    return np.concatenate(parts + [bits, np.array(SPECIAL), SIGNALLING_NAN])


@pytest.fixture(scope="module")
def c_math(tmp_path_factory):
    """The header's functions in a shared object built with the native FMUs' compiler flags."""
    from ftlm_native.build import c_compiler, compiler_flags

    cc = c_compiler()
    if cc is None:
        pytest.skip("no C compiler")
    d = tmp_path_factory.mktemp("ieee_math")
    (d / "ieee_math_test.c").write_text(C_SOURCE)
    lib = d / "libieee_math_test.so"
    subprocess.run([cc, *compiler_flags(), "-I", str(HEADER.parent), "-o", str(lib), str(d / "ieee_math_test.c")],
                   check=True, capture_output=True)
    so = ctypes.CDLL(str(lib))
    ptr = np.ctypeslib.ndpointer(dtype=np.float64, flags="C_CONTIGUOUS")
    funcs = {}
    for name in ("exp", "log1p", "cbrt"):
        f = getattr(so, f"{name}_n")
        f.argtypes, f.restype = [ptr, ptr, ctypes.c_long], None

        def call(x, f=f):
            x = np.ascontiguousarray(x, dtype=np.float64)
            y = np.empty_like(x)
            f(x, y, x.size)
            return y
        funcs[name] = call
    return funcs


FORMS = {"exp": (exp, exp_array), "log1p": (log1p, log1p_array), "cbrt": (cbrt, cbrt_array)}


@pytest.mark.parametrize("name", ["exp", "log1p", "cbrt"])
def test_scalar_numpy_and_c_give_the_same_bits(name, c_math):
    scalar, vector = FORMS[name]
    x = _arguments(name)
    assert x.size >= 1_000_000
    with np.errstate(over="ignore", invalid="ignore"):
        from_numpy = vector(x)
        bound = None
        if name == "exp":
            bound = np.empty_like(x)
            bind_exp(x, bound)()
    from_python = np.array([scalar(v) for v in x.tolist()])
    from_c = c_math[name](x)
    bits = from_python.view(np.uint64)
    for label, other in (("numpy", from_numpy), ("C", from_c), ("bind_exp", bound)):
        if other is None:
            continue
        differ = np.nonzero(other.view(np.uint64) != bits)[0]
        assert differ.size == 0, (f"{name}: {label} differs from Python in {differ.size} of {x.size}, e.g. "
                                  f"x = {x[differ[:3]].tolist()}: {from_python[differ[:3]].tolist()} vs "
                                  f"{other[differ[:3]].tolist()}")


def test_special_values():
    assert exp(0.0) == 1.0 and exp(-0.0) == 1.0 and exp(-INF) == 0.0 and exp(INF) == INF
    assert exp(-745.2) == 0.0 and exp(-745.13) == 5e-324 and exp(709.78) < INF and exp(709.79) == INF
    assert math.isnan(exp(NAN)) and math.isnan(log1p(NAN)) and math.isnan(cbrt(NAN))
    assert log1p(-1.0) == -INF and math.isnan(log1p(-1.5)) and log1p(INF) == INF
    assert math.copysign(1.0, log1p(-0.0)) == -1.0 and math.copysign(1.0, cbrt(-0.0)) == -1.0
    assert log1p(1e-300) == 1e-300 and log1p(-1e-300) == -1e-300
    assert cbrt(-27.0) == -3.0 and cbrt(8.0) == 2.0 and cbrt(-INF) == -INF and cbrt(2.0 ** -1074) > 0
    for v in (-1.0, -1e-4, 0.5, 3.0):
        assert log1p_array([v])[0] == log1p(v)


def _ulps(y: float, exact: Fraction) -> float:
    """|y - exact| in units of the last place of the exact value (normal range)."""
    _, e = math.frexp(float(exact))
    return float(abs(Fraction(y) - exact) / Fraction(2) ** (max(e, -1021) - 53))


@pytest.mark.parametrize("name, lo, hi, bound", [
    ("exp", -40.0, 0.0, 0.51), ("exp", -708.0, 709.0, 0.51), ("exp", -0.01, 0.01, 0.51),
    ("log1p", -1.0, -1e-4, 0.8), ("log1p", -0.3, 0.42, 0.8), ("log1p", 0.42, 1e300, 0.8),
    ("cbrt", 1.0, 8.0, 0.51), ("cbrt", 1e-300, 1e300, 0.51)])
def test_accuracy_against_correctly_rounded_values(name, lo, hi, bound):
    """Faithful rounding (< 1 ulp from the exact value), with the measured bounds: exp and cbrt
    0.51 ulp, log1p 0.8 ulp (measured up to 0.77; the C library's log1p here: 0.74)."""
    getcontext().prec = 50
    rng = np.random.default_rng(sum(f"{name} {lo}".encode()))
    if hi / max(abs(lo), 1e-300) > 1e6 and lo > 0:
        x = np.exp(rng.uniform(math.log(lo), math.log(hi), 3000))
    else:
        x = rng.uniform(lo, hi, 3000)
    exact = {"exp": lambda d: d.exp(), "log1p": lambda d: (d + 1).ln(),
             "cbrt": lambda d: d ** (Decimal(1) / 3)}[name]
    f = FORMS[name][0]
    worst = max(_ulps(f(v), Fraction(exact(Decimal(v)))) for v in x.tolist())
    assert worst < bound, f"{name} on [{lo}, {hi}]: {worst:.3f} ulp"


@pytest.mark.parametrize("name, ours, libm, args", [
    ("exp", exp_array, math.exp, lambda r: np.concatenate([r.uniform(-40, 0, 500_000), r.uniform(-708, 709, 500_000)])),
    ("log1p", log1p_array, math.log1p, lambda r: np.concatenate([-r.uniform(1e-4, 1, 500_000),
                                                                 np.exp(r.uniform(-50, 700, 500_000))]))])
def test_within_one_ulp_of_the_c_library(name, ours, libm, args):
    """Against math.exp / math.log1p (glibc here) on 10^6 arguments: never more than 1 ulp apart."""
    x = args(np.random.default_rng(5))
    a = ours(x).view(np.int64)
    b = np.array([libm(v) for v in x.tolist()]).view(np.int64)
    assert np.abs(a - b).max() <= 1
    assert np.mean(a != b) < 0.01   # two faithful roundings: they rarely disagree


def test_exp_is_monotone_and_underflows_exactly_to_zero():
    """Non-decreasing over consecutive doubles where K, k change, near 0 and through the
    subnormal range; exactly 0 below the underflow boundary, never negative."""
    switches = (np.arange(-800, 100) + 0.5) * (math.log(2) / 128)
    windows = [_neighbours(np.abs(switches), 300), -_neighbours(np.abs(switches), 300),
               -_neighbours([745.1332191019411, 708.3964185322641, 1e-10, 20.0, 1.0], 3000)]
    for w in windows:
        x = np.sort(w)
        y = exp_array(x)
        assert np.all(np.diff(y) >= 0.0)
    x = -np.exp(np.linspace(math.log(745.14), math.log(1e300), 10_000))
    assert np.all(exp_array(x) == 0.0) and np.all(exp_array(x).view(np.int64) == 0)   # +0, not -0
    tail = np.linspace(-745.13, -700.0, 100_000)
    assert np.all(np.diff(exp_array(tail)) >= 0.0) and np.all(exp_array(tail) > 0.0)


def test_constants_are_the_documented_values():
    getcontext().prec = 60
    ln2 = Fraction(Decimal(2).ln())
    assert ieee_math.INV_LN2_128 == float(128 / ln2)
    hi = Fraction(ieee_math.LN2_HI)
    assert hi.denominator <= 2 ** 32 and abs(hi - ln2) < Fraction(1, 2 ** 32)   # 32 significant bits
    assert ieee_math.LN2_LO == float(ln2 - hi)
    assert ieee_math.EXP_COEFFICIENTS == tuple(float(Fraction(1, math.factorial(n))) for n in (2, 3, 4, 5))
    assert ieee_math.LOG_COEFFICIENTS == tuple(float(Fraction(2, 2 * n + 1)) for n in range(1, 12))
    assert ieee_math.CBRT_COEFFICIENTS == tuple(float(c) for c in (Fraction(1, 3), Fraction(-1, 9),
                                                                  Fraction(5, 81), Fraction(-10, 243)))


def test_exp2_table_is_correctly_rounded():
    """T_j is the double nearest 2^(j/128) and T_j + t_j is within 2^-100 of it (exact rationals)."""
    assert len(ieee_math.EXP2_TABLE) == 128
    for j, (hi, lo) in enumerate(ieee_math.EXP2_TABLE):
        half_ulp = Fraction(2) ** (-53 if hi < 2 else -52)
        target = Fraction(2) ** j
        assert (Fraction(hi) - half_ulp) ** 128 < target < (Fraction(hi) + half_ulp) ** 128, j
        s = Fraction(hi) + Fraction(lo)
        eps = Fraction(1, 2 ** 100)
        assert (s * (1 - eps)) ** 128 < target < (s * (1 + eps)) ** 128, j


def test_header_repeats_the_python_constants():
    text = HEADER.read_text()
    table = re.search(r"FTLM_EXP2_TABLE\[128\]\[2\] = \{(.*?)\};", text, re.S).group(1)
    pairs = re.findall(r"\{([-0-9a-fx.p+]+), ([-0-9a-fx.p+]+)\}", table)
    assert [(float.fromhex(a), float.fromhex(b)) for a, b in pairs] == list(ieee_math.EXP2_TABLE)
    define = dict(re.findall(r"#define (FTLM_\w+) ([-0-9a-fx.p+]+)", text))
    assert float.fromhex(define["FTLM_INV_LN2_128"]) == ieee_math.INV_LN2_128
    assert float.fromhex(define["FTLM_LN2_HI"]) == ieee_math.LN2_HI
    assert float.fromhex(define["FTLM_LN2_LO"]) == ieee_math.LN2_LO

    def literals(function):
        body = text[text.index(f"double {function}(double x)"):]
        body = body[:body.index("\n}\n")]
        return [float.fromhex(v) for v in re.findall(r"-?0x[0-9a-f]\.[0-9a-f]+p[-+]\d+", body)]
    assert literals("ftlm_exp")[:4] == list(ieee_math.EXP_COEFFICIENTS)
    assert literals("ftlm_log1p")[:11] == list(ieee_math.LOG_COEFFICIENTS)
    assert literals("ftlm_cbrt")[:4] == list(ieee_math.CBRT_COEFFICIENTS)


@pytest.mark.parametrize("cc, fused", [("aarch64-linux-gnu-gcc", ("fmadd", "fmsub", "fnmadd", "fnmsub")),
                                        ("x86_64-w64-mingw32-gcc", ("vfmadd", "vfmsub", "vfnmadd", "vfnmsub"))])
def test_header_compiles_for_the_cross_targets_without_fused_operations(cc, fused, tmp_path):
    """The win64 and aarch64 builds: the header compiles warning-free as C99, and with
    -ffp-contract=off the object has no fused multiply-add (with contraction it has: the check
    can fail). Compiled only: nothing here runs the code on those targets."""
    if shutil.which(cc) is None:
        pytest.skip(f"{cc} is not installed")
    objdump = cc[:-len("gcc")] + "objdump"
    if shutil.which(objdump) is None:
        pytest.skip(f"{objdump} is not installed")
    src = tmp_path / "t.c"
    src.write_text(C_SOURCE)
    arch = [] if cc.startswith("aarch64") else ["-mfma"]      # x86-64: allow fma, so contraction could use it

    def fused_count(contract):
        obj = tmp_path / f"t_{contract}.o"
        subprocess.run([cc, "-std=c99", "-O2", f"-ffp-contract={contract}", "-fno-fast-math", *arch, "-Wall",
                        "-Wextra", "-Werror", "-pedantic", "-I", str(HEADER.parent), "-c", str(src), "-o", str(obj)],
                       check=True, capture_output=True)
        dis = subprocess.run([objdump, "-d", str(obj)], check=True, capture_output=True, text=True).stdout
        return sum(len(re.findall(rf"\s{f}\w*\s", dis)) for f in fused)
    assert fused_count("off") == 0
    assert fused_count("fast") > 0


AARCH64_PROGRAM = """#include <stdio.h>
#include <stdlib.h>
#include "ieee_math.h"
/* argv[1]: exp, log1p or cbrt; doubles in on stdin, results out on stdout (native byte order) */
int main(int argc, char **argv) {
    double x, y;
    int f;
    if (argc != 2) return 2;
    f = argv[1][0] == 'e' ? 0 : argv[1][0] == 'l' ? 1 : 2;
    while (fread(&x, sizeof x, 1, stdin) == 1) {
        y = f == 0 ? ftlm_exp(x) : f == 1 ? ftlm_log1p(x) : ftlm_cbrt(x);
        if (fwrite(&y, sizeof y, 1, stdout) != 1) return 1;
    }
    return 0;
}
"""


@pytest.mark.parametrize("name", ["exp", "log1p", "cbrt"])
def test_aarch64_build_gives_the_same_bits_under_qemu(name, tmp_path):
    """The header compiled for aarch64 (which has fused multiply-add instructions) with the
    native FMUs' -ffp-contract=off, run under qemu-aarch64: the same bits as Python on the
    same 10^6 arguments."""
    cc, qemu = shutil.which("aarch64-linux-gnu-gcc"), shutil.which("qemu-aarch64")
    if cc is None or qemu is None:
        pytest.skip("aarch64-linux-gnu-gcc or qemu-aarch64 is not installed")
    src, exe = tmp_path / "p.c", tmp_path / "p"
    src.write_text(AARCH64_PROGRAM)
    subprocess.run([cc, "-std=c99", "-O2", "-ffp-contract=off", "-fno-fast-math", "-Wall", "-Wextra", "-Werror",
                    "-static", "-I", str(HEADER.parent), str(src), "-o", str(exe)], check=True, capture_output=True)
    x = _arguments(name)
    run = subprocess.run([qemu, str(exe), name], input=x.astype("<f8").tobytes(), capture_output=True, timeout=300)
    assert run.returncode == 0, run.stderr
    from_aarch64 = np.frombuffer(run.stdout, dtype="<f8")
    expected = np.array([FORMS[name][0](v) for v in x.tolist()])
    assert from_aarch64.size == x.size
    differ = np.nonzero(from_aarch64.view(np.uint64) != expected.view(np.uint64))[0]
    assert differ.size == 0, f"{name}: aarch64 differs in {differ.size} of {x.size}, e.g. x = {x[differ[:3]].tolist()}"


def test_module_uses_no_libm_and_parses_as_python_310():
    """No math function but the exact integer isqrt (the table) and the exact frexp and ldexp
    (splitting and scaling by powers of two, normal results only), no numpy transcendental;
    nothing newer than Python 3.10 (math.cbrt is 3.11+)."""
    src = MODULE.read_text()
    tree = ast.parse(src, feature_version=(3, 10))
    imported = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert imported <= {("__future__", "annotations"), ("fractions", "Fraction"), ("math", "isqrt"),
                        ("math", "frexp"), ("math", "ldexp")}
    modules = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert modules == {"struct", "numpy"}
    allowed_np = {"array", "empty", "empty_like", "full_like", "where", "isfinite", "asarray", "ascontiguousarray",
                  "ndarray", "float64", "int64", "maximum", "minimum", "add", "subtract", "multiply", "take",
                  "bitwise_and", "right_shift", "left_shift", "concatenate", "full"}
    used = {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute) and isinstance(n.value, ast.Name)
            and n.value.id == "np"}
    assert used <= allowed_np, used - allowed_np


def test_vectorised_forms_raise_no_floating_point_error_on_their_domain():
    """No overflow, invalid or division flag from the special-case handling: exp only overflows
    where the result does (x > 709.78), log1p and cbrt never on finite arguments in their domain."""
    x = np.concatenate([-np.exp(np.linspace(-700, 700, 2000)), np.exp(np.linspace(-745, 709, 2000)), [0.0, -0.0]])
    with np.errstate(over="raise", invalid="raise", divide="raise"):
        exp_array(x[x <= 709.0])
        log1p_array(x[x > -1.0])
        cbrt_array(np.concatenate([x, [5e-324, -5e-324, 1.7976931348623157e308]]))


def test_bind_exp_checks_its_arrays_and_may_write_in_place():
    x = np.linspace(-30.0, 0.0, 64)
    expected = exp_array(x)
    y = x.copy()
    assert bind_exp(y, y)() is y and np.array_equal(y, expected)
    for bad in (np.zeros(4, dtype=np.float32), np.zeros((2, 2)), np.zeros(8)[::2], [0.0]):
        with pytest.raises(ValueError, match="bind_exp"):
            bind_exp(bad, np.zeros(4))
    with pytest.raises(ValueError, match="differ in shape"):
        bind_exp(np.zeros(4), np.zeros(5))
