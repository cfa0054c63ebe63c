"""What a non-Python host needs to run our pythonfmu FMUs: ``ftlm host-env``.

pythonfmu's FMU binary calls into CPython but is not linked against
libpython, and it starts the interpreter with a bare ``Py_Initialize()``. A
host that is not a Python process (OMSimulator, libcosim's C/C++ API, a C
master) therefore needs, for the Python whose numpy the FMUs should use:

* that Python's shared **libpython** in the global symbol scope, before the
  FMU is loaded: ``LD_PRELOAD`` on Linux;
* **PYTHONHOME**, because a bare ``Py_Initialize()`` otherwise derives its
  prefix from the first ``python3`` on ``PATH``, whose standard library may
  belong to another version (seen: ``No module named 'math'``);
* **PYTHONPATH** with the site-packages of the virtual environment, if this
  Python runs in one (the home is the base installation, whose site-packages
  may have no numpy), and ``PYTHONNOUSERSITE=1`` if the environment hides the
  user's site-packages.

:func:`host_environment` finds these for the running interpreter;
:func:`shell_lines` writes them as ``export`` lines for
``eval "$(ftlm host-env)"``. Tested with our C host (tests/c_host/fmi_host.c,
tests/test_host_env.py); the recipe is in docs/interop.md.

On Windows pythonfmu's DLL *is* linked, against ``python3.dll`` (the stable ABI), so
there is nothing to preload: the folder of ``python3.dll`` goes first on ``PATH``, and
PYTHONHOME, PYTHONPATH and PYTHONNOUSERSITE are the same as on Linux
(:func:`windows_host_environment`). :func:`powershell_lines` and :func:`cmd_lines`
write any environment for those two shells (``ftlm host-env --shell powershell|cmd``),
every value quoted for that shell. Not run on Windows: we have no Windows CPython here.
"""
from __future__ import annotations

import os
import re
import site
import sys
import sysconfig
from dataclasses import dataclass, field
from pathlib import Path, PureWindowsPath

from ftlm_io.errors import FtlmError

__all__ = ["HostEnvironment", "host_environment", "shell_lines", "shell_warnings", "environ_for_host",
           "find_libpython", "windows_host_environment", "powershell_lines", "cmd_lines", "SHELLS"]

SHELLS = ("posix", "powershell", "cmd")


@dataclass(frozen=True)
class HostEnvironment:
    """The libpython to preload and the environment variables a non-Python host needs."""

    python: str  # the interpreter this describes (sys.executable)
    version: str  # e.g. "3.11.7"
    libpython: Path | PureWindowsPath   # Linux: the .so to preload; Windows: python3.dll, whose folder goes on PATH
    variables: dict[str, str] = field(default_factory=dict)  # PYTHONHOME, PYTHONPATH, ...
    # the paths a variable's value was joined from (PYTHONPATH: os.pathsep between them)
    entries: dict[str, tuple[str, ...]] = field(default_factory=dict)

    @property
    def windows(self) -> bool:
        return isinstance(self.libpython, PureWindowsPath)


def _version_tag() -> str:
    return f"{sys.version_info.major}.{sys.version_info.minor}{getattr(sys, 'abiflags', '')}"


def _loaded_libpython(maps: str = "/proc/self/maps") -> Path | None:
    """The libpython this very process runs on, if the interpreter is linked against one."""
    pattern = re.compile(rf"/libpython{re.escape(_version_tag())}\.so(\.[0-9.]+)?$")
    try:
        with open(maps) as lines:
            for line in lines:
                path = line.rstrip("\n").split(None, 5)[-1]
                if pattern.search(path) and os.path.isfile(path):
                    return Path(path)
    except OSError:
        pass
    return None


def _candidates(config_var, base_prefix: str) -> list[Path]:
    """Where the shared libpython of this interpreter's installation would be."""
    names = [name for name in (config_var("INSTSONAME"), config_var("LDLIBRARY"), f"libpython{_version_tag()}.so")
             if name and ".so" in name]
    libdir, multiarch = config_var("LIBDIR"), config_var("MULTIARCH")
    dirs = [d for d in (libdir, libdir and multiarch and os.path.join(libdir, multiarch), config_var("LIBPL"),
                        os.path.join(base_prefix, "lib")) if d]
    paths = []
    for d in dirs:
        for name in dict.fromkeys(names):
            path = Path(d) / name
            if path not in paths:
                paths.append(path)
    return paths


def find_libpython(config_var=sysconfig.get_config_var, maps: str = "/proc/self/maps",
                   base_prefix: str = sys.base_prefix) -> Path:
    """Full path of the shared libpython that matches the running interpreter.

    First the one mapped into this process (a Python built with
    ``--enable-shared``, e.g. pyenv with ``PYTHON_CONFIGURE_OPTS=--enable-shared``,
    or a distribution's Python); else the installation's own, from sysconfig's
    ``INSTSONAME``/``LDLIBRARY`` in ``LIBDIR`` (also ``LIBDIR/MULTIARCH``, as on
    Debian) or ``base_prefix/lib`` (an installation moved after its build). A statically linked interpreter with no shared library next to it
    is an error that says what to do.
    """
    loaded = _loaded_libpython(maps)
    if loaded is not None:
        return loaded
    candidates = _candidates(config_var, base_prefix)
    for path in candidates:
        if path.is_file():
            return path
    shared = "statically linked (Py_ENABLE_SHARED = 0)" if not config_var("Py_ENABLE_SHARED") else "not linked"
    looked = ", ".join(str(p) for p in candidates) or "(sysconfig names no shared library)"
    raise FtlmError(
        f"this Python ({sys.executable}, {sys.version.split()[0]}) is {shared} against a shared libpython and "
        f"none was found (looked for {looked}); a non-Python host needs one: use a Python built with "
        f"--enable-shared (pyenv: PYTHON_CONFIGURE_OPTS=--enable-shared pyenv install {sys.version.split()[0]}; "
        f"distribution and conda Pythons ship libpython), or use the native FMUs, which need no Python"
    )


def _venv_site_packages() -> list[str]:
    """site-packages of the virtual environment this Python runs in ([] outside one)."""
    if sys.prefix == sys.base_prefix:
        return []
    prefix = os.path.realpath(sys.prefix)
    return [p for p in dict.fromkeys(site.getsitepackages())
            if os.path.isdir(p) and os.path.realpath(p).startswith(prefix + os.sep)]


def host_environment() -> HostEnvironment:
    """What a non-Python host needs to run our pythonfmu FMUs with this interpreter (Linux, Windows)."""
    windows = sys.platform == "win32"
    if not (windows or sys.platform.startswith("linux")):
        raise FtlmError(f"ftlm host-env supports Linux and Windows (this is {sys.platform}); pythonfmu's FMUs ship "
                        "Linux and Windows binaries only")
    try:
        import numpy  # noqa: F401  (the FMUs' one dependency outside their resources/)
    except ImportError:
        raise FtlmError(f"numpy is not importable from this Python ({sys.executable}); the FMUs need it: "
                        "pip install numpy, or run ftlm host-env with the Python that has it") from None
    if windows:
        dll = Path(sys.base_prefix) / "python3.dll"
        if not dll.is_file():
            raise FtlmError(f"this Python ({sys.executable}) has no {dll}: pythonfmu's Windows DLL loads python3.dll; "
                            "use a python.org or conda CPython, or the native FMUs, which need no Python")
        # on Windows site.getsitepackages() names the venv's root too: only the site-packages folders
        return windows_host_environment(sys.executable, sys.version.split()[0], sys.base_prefix,
                                        [p for p in _venv_site_packages() if Path(p).name.lower() == "site-packages"],
                                        site.ENABLE_USER_SITE)
    variables = {"PYTHONHOME": sys.base_prefix}
    site_packages = _venv_site_packages()
    if site_packages:
        variables["PYTHONPATH"] = os.pathsep.join(site_packages)
    if not site.ENABLE_USER_SITE:
        variables["PYTHONNOUSERSITE"] = "1"
    return HostEnvironment(python=sys.executable, version=sys.version.split()[0], libpython=find_libpython(),
                           variables=variables, entries={"PYTHONPATH": tuple(site_packages)} if site_packages else {})


def _quoted(text: str) -> str:
    """``text`` as one POSIX shell word: single quotes, each ``'`` written as ``'\\''``; any
    character (newline, ``$``, backquote) stays literal."""
    return "'" + text.replace("'", "'\\''") + "'"


def _shown(text: str) -> str:
    """``text`` safe for a comment line: control characters and non-ASCII escaped (a newline
    in a path would end the comment and run the rest of the path as a command)."""
    return ascii(text)[1:-1]


# the characters that split each variable's value into entries: a path holding one cannot be
# given there (ld.so splits LD_PRELOAD on spaces and colons; Python splits PYTHONPATH on
# os.pathsep and PYTHONHOME on ':' into prefix and exec_prefix)
_SEPARATORS = {"LD_PRELOAD": " :", "PYTHONPATH": os.pathsep, "PYTHONHOME": ":"}


def shell_warnings(env: HostEnvironment) -> list[str]:
    """One line per value the host's loader or Python would split into other paths."""
    values = {"LD_PRELOAD": [str(env.libpython)],
              **{name: env.entries.get(name, (value,)) for name, value in env.variables.items()}}
    warnings = []
    for name, paths in values.items():
        for path in paths:
            found = sorted({repr(c) for c in _SEPARATORS.get(name, "") if c in path})
            if found:
                warnings.append(f"{name}: the path '{_shown(path)}' holds {' and '.join(found)}, which "
                                f"{'ld.so' if name == 'LD_PRELOAD' else 'Python'} reads as a separator: the host "
                                "will not find it there (use a link or copy at a path without)")
    return warnings


def shell_lines(env: HostEnvironment) -> list[str]:
    """POSIX shell lines for ``eval "$(ftlm host-env)"``: every value single-quoted, no raw path
    in the comment; LD_PRELOAD and PYTHONPATH keep what was set before."""
    lines = [f"# ftlm host-env: a non-Python host running our pythonfmu FMUs with {_shown(env.python)} "
             f"(CPython {_shown(env.version)})",
             f'export LD_PRELOAD={_quoted(str(env.libpython))}"${{LD_PRELOAD:+:$LD_PRELOAD}}"']
    for name, value in env.variables.items():
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", name):
            raise FtlmError(f"ftlm host-env: {name!r} is not a shell variable name")
        if name == "PYTHONPATH":
            lines.append(f'export PYTHONPATH={_quoted(value)}"${{PYTHONPATH:+:$PYTHONPATH}}"')
        else:
            lines.append(f"export {name}={_quoted(value)}")
    return lines


def windows_host_environment(python: str, version: str, base_prefix: str, site_packages: list[str],
                             user_site: bool) -> HostEnvironment:
    """What a Windows host needs for our pythonfmu FMUs with the CPython installed in ``base_prefix``
    (its python3.dll there), run from a venv with ``site_packages`` ([] outside one): from the
    arguments only, so that it can be tested anywhere."""
    variables = {"PYTHONHOME": base_prefix}
    if site_packages:
        variables["PYTHONPATH"] = ";".join(site_packages)
    if not user_site:
        variables["PYTHONNOUSERSITE"] = "1"
    return HostEnvironment(python=python, version=version, libpython=PureWindowsPath(base_prefix) / "python3.dll",
                           variables=variables)


def _assignments(env: HostEnvironment) -> list[tuple[str, str, str | None]]:
    """(name, value, separator) of each variable: ``value`` replaces what ``name`` holds, or, with a
    separator, goes before it. Linux: libpython is preloaded; Windows: python3.dll's folder leads PATH."""
    separator = ";" if env.windows else ":"
    first = ("PATH", str(env.libpython.parent), ";") if env.windows else ("LD_PRELOAD", str(env.libpython), ":")
    return [first] + [(name, value, separator if name == "PYTHONPATH" else None)
                      for name, value in env.variables.items()]


def _comment(env: HostEnvironment) -> str:
    # the version only: no path in a comment, where a line break in it would start a command
    return ("ftlm host-env: a non-Python host running our pythonfmu FMUs with CPython "
            + re.sub(r"[^0-9A-Za-z.+]", "", env.version))


def _powershell_quoted(text: str) -> str:
    """A PowerShell verbatim string: inside single quotes only a quote is special, written twice
    (PowerShell takes the typographic single quotes for quotes too)."""
    return "'" + re.sub("(['\u2018\u2019\u201a\u201b])", r"\1\1", text) + "'"


def powershell_lines(env: HostEnvironment) -> list[str]:
    """PowerShell lines for ``ftlm host-env --shell powershell | Out-String | Invoke-Expression``;
    PATH (Windows), LD_PRELOAD (Linux) and PYTHONPATH keep what they held, after ours."""
    lines = [f"# {_comment(env)}"]
    for name, value, separator in _assignments(env):
        if separator:
            lines.append(f"$env:{name} = {_powershell_quoted(value)} + "
                         f"$(if ($env:{name}) {{ {_powershell_quoted(separator)} + $env:{name} }})")
        else:
            lines.append(f"$env:{name} = {_powershell_quoted(value)}")
    return lines


def _cmd_value(name: str, text: str) -> str:
    """``text`` inside ``set "NAME=..."`` of a batch file: the quotes keep & | < > ^ ( ) literal, and
    a percent sign is written twice. A double quote or a line break cannot be written there (no
    Windows path holds one): an error, never a silently different value."""
    bad = sorted({c for c in text if c in '"\r\n\0'})
    if bad:
        raise FtlmError(f"ftlm host-env --shell cmd: {name} = {text!r} holds {', '.join(map(repr, bad))}, which a "
                        "cmd.exe batch file cannot quote; use --shell powershell")
    return text.replace("%", "%%")


def cmd_lines(env: HostEnvironment) -> list[str]:
    """cmd.exe lines for a batch file: ``ftlm host-env --shell cmd > ftlm-env.cmd``, then
    ``call ftlm-env.cmd`` (delayed expansion off, cmd's default). PATH and PYTHONPATH keep what they
    held, after ours."""
    if not env.windows:
        raise FtlmError("ftlm host-env --shell cmd: cmd.exe is a Windows shell and this Python is not a Windows "
                        "one; run ftlm host-env with the Windows Python, or use --shell posix or powershell")
    lines = [f"@rem {_comment(env)}"]
    for name, value, separator in _assignments(env):
        quoted = _cmd_value(name, value)
        if separator:
            lines.append(f'@if defined {name} (set "{name}={quoted}{separator}%{name}%") else (set "{name}={quoted}")')
        else:
            lines.append(f'@set "{name}={quoted}"')
    return lines


def environ_for_host(env: HostEnvironment, base: dict[str, str] | None = None) -> dict[str, str]:
    """``base`` (default: os.environ) with ``env`` applied as the shell lines would: for subprocess calls."""
    result = dict(os.environ if base is None else base)
    result["LD_PRELOAD"] = ":".join(p for p in (str(env.libpython), result.get("LD_PRELOAD")) if p)
    for name, value in env.variables.items():
        if name == "PYTHONPATH" and result.get("PYTHONPATH"):
            value = value + os.pathsep + result["PYTHONPATH"]
        result[name] = value
    return result


def run(args) -> int:
    """``ftlm host-env [--shell posix|powershell|cmd]``: print the lines that set the environment
    (a path's bytes as they are, non-UTF-8 too); for the POSIX shell, a path the host could not
    use is a warning on stderr."""
    shell = getattr(args, "shell", "posix")
    env = host_environment()
    if shell == "posix":
        for warning in shell_warnings(env):
            print(f"ftlm: warning: {warning}", file=sys.stderr)
        lines = shell_lines(env)
    elif shell == "powershell":
        lines = powershell_lines(env)
    else:
        lines = cmd_lines(env)
    sys.stdout.flush()
    sys.stdout.buffer.write(("\n".join(lines) + "\n").encode("utf-8", "surrogateescape"))
    sys.stdout.flush()
    return 0
