"""The compiled part of the package: the master's stepping loop (ftlm_cosim/stepping.c) and the
result CSV's number formatter (ftlm_cosim/csv_text.c, with its table of powers of ten
pow10_table.h, written by ftlm_cosim/pow10_table.py), in one library.

Everything else is in pyproject.toml. The loop is a plain C shared library that ftlm_cosim.stepping
loads with ctypes (no Python C API: one build per platform, and ctypes releases the GIL around the
call, which pythonfmu FMUs and FMU log callbacks need, and which lets the CSV writer's thread
format while the master steps; ftlm_cosim.result_rows loads the same library). It is built as the
extension module ``ftlm_cosim._stepping`` only so that setuptools compiles it at ``pip install`` (editable installs
too) and puts it into the wheel next to the package; it has no module init and is never imported.
"""
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


class BuildPlainLibrary(build_ext):
    """build_ext for a C library without PyInit_: nothing to export beyond its own functions."""

    def get_export_symbols(self, ext):
        return ext.export_symbols

    def build_extensions(self):
        for ext in self.extensions:
            if self.compiler.compiler_type == "msvc":
                ext.extra_compile_args = ["/O2", "/fp:precise"]
        super().build_extensions()


# -O2 after Python's own -O3; -ffp-contract=off: no fused multiply-add, so the loop's
# y * factor + offset rounds twice as numpy does (the results are compared bit for bit); the
# formatter is integer arithmetic only.
# optional: without a C compiler the install still succeeds (setuptools warns), and a run
# says in one line that the loop is missing and to reinstall with a C compiler
STEPPING = Extension("ftlm_cosim._stepping", sources=["ftlm_cosim/stepping.c", "ftlm_cosim/csv_text.c"],
                     depends=["ftlm_cosim/pow10_table.h"],
                     extra_compile_args=["-O2", "-ffp-contract=off", "-fno-fast-math"], optional=True)

setup(ext_modules=[STEPPING], cmdclass={"build_ext": BuildPlainLibrary})
