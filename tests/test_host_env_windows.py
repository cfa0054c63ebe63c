"""``ftlm host-env --shell powershell|cmd``: what a Windows host needs for our pythonfmu FMUs
(python3.dll's folder on PATH, PYTHONHOME, PYTHONPATH, PYTHONNOUSERSITE), every value quoted
for the shell.

No Windows CPython runs here, so the Windows environment is built from given paths
(``windows_host_environment``). The cmd lines run in wine's cmd.exe, which must set every
variable to exactly our value; the PowerShell lines are checked against PowerShell's rule for
single-quoted strings (no PowerShell here either).
"""
from __future__ import annotations

import re
import zipfile

import pytest

from ftlm import host_env
from ftlm.cli import main
from ftlm_io.errors import FtlmError

AWKWARD_HOME = "C:\\Program Files\\Py (x64) 100% & ^up! O'Brien’s"
AWKWARD_SITE = "D:\\Users\\A&B <C>|x; $env:HOME `n\\venv\\Lib\\site-packages"


def _awkward(user_site=False):
    return host_env.windows_host_environment("D:\\venv\\Scripts\\python.exe", "3.12.4", AWKWARD_HOME,
                                             [AWKWARD_SITE, "E:\\second\\site-packages"], user_site)


def test_windows_environment_puts_python3_dll_first_on_path_and_names_home_and_site_packages():
    env = _awkward()
    assert env.windows and str(env.libpython) == AWKWARD_HOME + "\\python3.dll"
    assert env.variables == {"PYTHONHOME": AWKWARD_HOME, "PYTHONPATH": AWKWARD_SITE + ";E:\\second\\site-packages",
                             "PYTHONNOUSERSITE": "1"}
    assert "PYTHONNOUSERSITE" not in _awkward(user_site=True).variables
    assert host_env._assignments(env)[0] == ("PATH", AWKWARD_HOME, ";")


def _powershell_literal(text):
    """The value of a PowerShell single-quoted string: a doubled quote (any of PowerShell's four
    single quotes) is one, a lone one ends the string."""
    assert text[0] == "'"
    out, i = [], 1
    quotes = "'\u2018\u2019\u201a\u201b"
    while True:
        c = text[i]
        if c in quotes:
            if i + 1 < len(text) and text[i + 1] in quotes:
                out.append(c)
                i += 2
                continue
            return "".join(out), text[i + 1:]
        out.append(c)
        i += 1


def test_powershell_lines_give_each_variable_our_value_and_keep_path():
    lines = host_env.powershell_lines(_awkward())
    assert lines[0] == "# ftlm host-env: a non-Python host running our pythonfmu FMUs with CPython 3.12.4"
    values = {}
    for line in lines[1:]:
        name, rest = re.fullmatch(r"\$env:(\w+) = (.*)", line).groups()
        values[name], tail = _powershell_literal(rest)
        if name in ("PATH", "PYTHONPATH"):     # ours first, then what it held, only if it held something
            assert tail == f" + $(if ($env:{name}) {{ ';' + $env:{name} }})"
        else:
            assert tail == ""
    assert values == {"PATH": AWKWARD_HOME, "PYTHONHOME": AWKWARD_HOME,
                      "PYTHONPATH": AWKWARD_SITE + ";E:\\second\\site-packages", "PYTHONNOUSERSITE": "1"}


def test_cmd_lines_set_each_variable_to_our_value_in_wines_cmd(wine_prefix, tmp_path):
    from c_host_tools import EMULATED_PLATFORMS

    # wine's cmd reads a batch file in the ANSI code page: ASCII here; and cmd cannot take every
    # value (next test): an awkward one it can
    home, site = AWKWARD_HOME.replace("’", "'"), AWKWARD_SITE.replace("`n", "")
    env = host_env.windows_host_environment("D:\\v\\python.exe", "3.12.4", home, [site], False)
    batch = tmp_path / "ftlm-env.cmd"
    batch.write_text("\r\n".join(host_env.cmd_lines(env)) + "\r\n", encoding="ascii")
    wine = EMULATED_PLATFORMS["win64"]
    shown = wine.run_command(["cmd", "/c", f"call {wine.path(batch)}&set PYTHON&path"],
                             {**wine_prefix, "PYTHONPATH": "C:\\before"})
    assert shown.returncode == 0, shown.stderr
    got = dict(line.split("=", 1) for line in shown.stdout.replace("\r", "").splitlines() if "=" in line)
    assert got["PYTHONHOME"] == home and got["PYTHONNOUSERSITE"] == "1"
    assert got["PYTHONPATH"] == site + ";C:\\before"           # ours, then what was there
    assert got["PATH"].startswith(home + ";C:\\windows")      # ours, then wine's


def test_cmd_refuses_a_value_it_cannot_quote_and_a_linux_environment():
    env = host_env.windows_host_environment("p", "3.12.4", 'C:\\a"b', [], True)
    with pytest.raises(FtlmError, match=r"PATH = 'C:\\\\a\"b' holds '\"', which a cmd.exe batch file cannot quote"):
        host_env.cmd_lines(env)
    linux = host_env.HostEnvironment("python", "3.11.7", host_env.Path("/usr/lib/libpython3.11.so"), {})
    with pytest.raises(FtlmError, match="cmd.exe is a Windows shell"):
        host_env.cmd_lines(linux)


def test_no_path_reaches_a_comment_line():
    # a path with a line break in a comment would start a command: the comment names the version only
    env = host_env.windows_host_environment("C:\\x\nrm -r\\python.exe", "3.12.4\nevil", "C:\\P", [], True)
    assert host_env.powershell_lines(env)[0].endswith("CPython 3.12.4evil")
    assert host_env.cmd_lines(env)[0] == "@rem ftlm host-env: a non-Python host running our pythonfmu FMUs with " \
                                         "CPython 3.12.4evil"


def test_host_env_shell_option(capsys):
    assert main(["host-env", "--shell", "powershell"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("# ftlm host-env") and out[1].startswith("$env:LD_PRELOAD = '")   # Linux: preload
    assert main(["host-env"]) == 0
    assert capsys.readouterr().out.splitlines()[1].startswith("export LD_PRELOAD=")       # the default: posix
    assert main(["host-env", "--shell", "cmd"]) == 1
    assert "ftlm: error: ftlm host-env --shell cmd: cmd.exe is a Windows shell" in capsys.readouterr().err


def test_pythonfmu_windows_dlls_import_python3_dll(built_products):
    # what the docs tell a Windows user rests on this: our pythonfmu FMUs' DLLs load python3.dll
    # (the stable ABI), the FMI 2.0 ones also the Visual C++ runtime
    from test_native_platforms import _pe_header

    for key, folder in (("FTLMPlant", "win64"), ("fmi3:FTLMPlant", "x86_64-windows")):
        with zipfile.ZipFile(built_products[key]) as zf:
            dll = zf.read(f"binaries/{folder}/FTLMPlant.dll")
        imports = {name.lower() for name in _pe_header(dll)[2]}
        assert "python3.dll" in imports and "kernel32.dll" in imports
        if key == "FTLMPlant":
            assert {"msvcp140.dll", "vcruntime140.dll", "vcruntime140_1.dll"} <= imports
