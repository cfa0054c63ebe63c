"""Build our FMUs, reproducibly: FMI 2.0 with pythonfmu, FMI 3.0 with pythonfmu3, from the same slaves.

Each FMU is one slave script of this folder plus the files it needs at run
time: :mod:`adapter_core` (with :mod:`pythonfmu_exit_guard`), the binding of
its FMI version (:mod:`fmi2_adapter`, or :mod:`fmi3_adapter` with
:mod:`fmi3_description`) and the plain package that holds its physics or
control law. The importer's Python needs only numpy (pythonfmu's native loader
finds everything else inside the FMU's resources folder).

The slave classes derive from the version-neutral ``adapter_core.AdapterSlave``;
the class an FMU exports is written into a generated entry script,
``resources/<Model>_fmi<version>.py``, which pythonfmu's loader imports
(``slavemodule.txt``)::

    class FTLMPlant(Slave, fmi2_adapter.Fmi2Adapter)              # FMI 2.0
    class FTLMPlant(Slave, fmi3_adapter.Fmi3Adapter, Fmi3Slave)   # FMI 3.0

pythonfmu3's loader finds the class by a regular expression over the script
that needs the word ``Fmi3Slave`` among the bases; pythonfmu's picks the class
with the longest MRO. Every module name is the same in both versions except the
binding and the entry, so FMUs of both versions can share one Python process
(all pythonfmu FMUs of a process import their modules into one interpreter, by
name: the first FMU loaded provides ``plant_slave`` to every later one).

The packages are found where Python imports them from (a checkout or
site-packages) and only their ``.py`` files are shipped. pythonfmu and
pythonfmu3 write a time-based guid / instantiationToken (uuid1, which also
carries the builder's node id), the build time and a zip with the files' dates
in file-system order, so two builds of the same sources differ;
:func:`make_reproducible` rewrites the FMU:

* ``guid`` (FMI 2.0) or ``instantiationToken`` (FMI 3.0): a name-based uuid5
  over the FMU's content (every member's name and bytes, the modelDescription
  without its guid and date), so it changes exactly when the FMU changes.
  Neither binary compares the guid / token the importer passes with anything
  (``CppfmuInstantiateSlave`` ignores the argument), and our slaves do not read it;
* ``generationTool``: ``ftlm <release> (pythonfmu <version>)`` or ``(pythonfmu3 <version>)``;
* ``generationDateAndTime``: removed, or ``SOURCE_DATE_EPOCH`` when it is set;
* FMI 2.0: every Real ``start``, which pythonfmu 0.7.0 writes with ``%.16g`` (one digit
  short of a round trip: ``Reference.amplitude_2`` came out 1 ulp off), is rewritten to
  ``repr`` of the value a fresh instance of the slave holds (:func:`slave_real_defaults`),
  the shortest text that parses back to exactly the FMU's own default;
* the zip: sorted members, one fixed timestamp, fixed modes
  (:func:`ftlm_io.archive.write_zip`, the writer of every FMU and SSP we build).
"""
from __future__ import annotations

import contextlib
import hashlib
import importlib.util
import io
import math
import re
import shutil
import sys
import tempfile
import time
import uuid
import zipfile
from pathlib import Path

from ftlm_io.archive import source_date_epoch, write_zip
from ftlm_io.version import generation_tool

HERE = Path(__file__).resolve().parent

# model name -> (slave script, what it needs at run time besides the adapter modules);
# "name.py" is a module of this folder, a bare name one of our packages (located by
# import, so a checkout and an installed wheel ship the same files). All of it goes
# into resources/.
MODELS = {
    "FTLMPlant": ("plant_slave.py", ("ftlm_plant", "plant_io.py")),
    "FixedTimeController": ("fixed_time_slave.py", ("ftlm_controller", "controller_io.py")),
    "PSFController": ("psf_slave.py", ("ftlm_controller", "controller_io.py")),
    "Reference": ("reference_slave.py", ("ftlm_controller", "reference_io.py")),
}
FMI_VERSIONS = (2, 3)
# the modules of this folder every FMU of a version ships besides its slave's
ADAPTER_FILES = {2: ("adapter_core.py", "pythonfmu_exit_guard.py", "fmi2_adapter.py"),
                 3: ("adapter_core.py", "pythonfmu_exit_guard.py", "fmi3_adapter.py", "fmi3_description.py")}
# the attribute that identifies the FMU's build in each version's modelDescription.xml
_ID_ATTRIBUTE = {2: "guid", 3: "instantiationToken"}

# a fixed namespace for the guids of our pythonfmu FMUs (uuid5 = SHA-1 of namespace + name)
GUID_NAMESPACE = uuid.UUID("3a0c5e1f-7d4b-4f0e-9c62-5b8e2f1d0a47")


def package_dir(name: str) -> Path:
    """The folder of our package ``name``: beside this package (a checkout or site-packages:
    the distribution installs them together), else where Python imports it from.

    Not importlib's answer first: an FMU loaded or built in this process may have imported
    the package from its own, temporary resources folder (pythonfmu puts that folder on
    sys.path), and find_spec then names that copy, which may be gone."""
    beside = HERE.parent / name
    if (beside / "__init__.py").is_file():
        return beside.resolve()
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise ValueError(f"{name} is not an importable package")
    return Path(next(iter(spec.submodule_search_locations))).resolve()


def _stage_package(name: str, stage: Path) -> Path:
    """Copy the ``.py`` files of package ``name`` (subpackages included) to ``stage/name``."""
    src = package_dir(name)
    dest = stage / name
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src)
        if "__pycache__" in rel.parts:
            continue
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, dest / rel)
    return dest


def entry_module(model: str, fmi_version: int) -> str:
    return f"{model}_fmi{fmi_version}"


def entry_script(model: str, fmi_version: int) -> str:
    """The script pythonfmu (3) builds from: the exported class over the slave class."""
    slave = Path(MODELS[model][0]).stem
    head = (f'"""{model} as an FMI {fmi_version}.0 co-simulation slave (written by fmu_src/build.py):\n'
            f'the slave class {slave}.{model} with the FMI {fmi_version}.0 binding."""\n')
    if fmi_version == 2:
        return (head + "import fmi2_adapter\n"
                f"from {slave} import {model} as Slave\n\n"
                "fmi2_adapter.keep_entry_globals(globals())  # see fmi2_adapter.keep_entry_globals\n\n\n"
                f"class {model}(Slave, fmi2_adapter.Fmi2Adapter):\n"
                "    pass\n")
    return (head + "import fmi3_adapter\n"
            "from pythonfmu3 import Fmi3Slave\n"
            f"from {slave} import {model} as Slave\n\n\n"
            f"class {model}(Slave, fmi3_adapter.Fmi3Adapter, Fmi3Slave):\n"
            "    pass\n")


def build_fmu(model: str, out_dir: Path, fmi_version: int = 2) -> Path:
    """Build the FMI ``fmi_version``.0 FMU of ``model`` into ``out_dir``; return its path."""
    if fmi_version not in FMI_VERSIONS:
        raise ValueError(f"FMI version {fmi_version!r}: 2 or 3")
    script, shipped = MODELS[model]
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"ftlm-{model}-fmi{fmi_version}-") as tmp:
        # the builders import the entry script from its folder: our modules go beside it
        stage = Path(tmp) / "stage"
        stage.mkdir()
        entry = stage / f"{entry_module(model, fmi_version)}.py"
        entry.write_text(entry_script(model, fmi_version))
        modules = [script, *ADAPTER_FILES[fmi_version], *(n for n in shipped if n.endswith(".py"))]
        for name in modules:
            shutil.copyfile(HERE / name, stage / name)
        project_files = [stage / name for name in modules]
        project_files += [_stage_package(n, Path(tmp) / "packages") for n in shipped if not n.endswith(".py")]
        # pythonfmu prints nothing useful on success; keep the CLI output ours.
        with contextlib.redirect_stdout(io.StringIO()), _restored_sys_path():
            if fmi_version == 2:
                from pythonfmu.builder import FmuBuilder

                raw = FmuBuilder.build_FMU(entry, dest=Path(tmp) / f"{model}.fmu",
                                           project_files=project_files, canGetAndSetFMUstate=True)
            else:
                from pythonfmu3.builder import FmuBuilder as Fmu3Builder

                raw = Fmu3Builder.build_FMU(entry, dest=Path(tmp) / "fmi3", project_files=project_files)
        real_starts = slave_real_defaults(entry, model) if fmi_version == 2 else None
        return make_reproducible(Path(raw), out_dir / f"{model}.fmu", fmi_version, real_starts=real_starts)


def slave_real_defaults(entry: Path, model: str) -> dict[str, float]:
    """The Real variables of a fresh instance of the class the FMU exports (from its entry
    script ``entry``, imported the way pythonfmu's builder does): name -> the value
    fmi2GetReal returns before anything is set."""
    with contextlib.redirect_stdout(io.StringIO()), _restored_sys_path():
        sys.path.insert(0, str(entry.parent))
        spec = importlib.util.spec_from_file_location(entry.stem, entry)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        instance = getattr(module, model)(instance_name="defaults", resources=str(entry.parent))
    return {row.name: instance.values[instance.index[row.name]] for row in instance.interface if row.type == "Real"}


def build_fmus(out_dir: Path, fmi_version: int = 2) -> dict[str, Path]:
    """Build every FMU of the product into ``out_dir``; model name -> path."""
    return {model: build_fmu(model, out_dir, fmi_version) for model in MODELS}


@contextlib.contextmanager
def _restored_sys_path():
    """pythonfmu's builder leaves the entry script's (temporary) folder on sys.path."""
    saved = list(sys.path)
    try:
        yield
    finally:
        sys.path[:] = saved


# ----------------------------------------------------------------------------- reproducibility
_ROOT_TAG = re.compile(r"<fmiModelDescription\s[^>]*>")


def _attribute(name: str) -> re.Pattern:
    return re.compile(rf'\s{name}="[^"]*"')


def _set_attribute(tag: str, name: str, value: str | None) -> str:
    """``tag`` (the root start tag) with attribute ``name`` set to ``value`` (None: removed)."""
    pattern = _attribute(name)
    if value is None:
        return pattern.sub("", tag, count=1)
    new = f' {name}="{value}"'
    if pattern.search(tag):
        return pattern.sub(lambda _m: new, tag, count=1)
    return tag[:-1] + new + ">"


def content_guid(members: dict[str, bytes], model_description: str) -> str:
    """uuid5 over the FMU: every member's name and bytes, and the modelDescription
    (given without guid and generationDateAndTime, so neither feeds into itself)."""
    digest = hashlib.sha256()
    for name in sorted(members):
        digest.update(name.encode() + b"\0" + len(members[name]).to_bytes(8, "big") + members[name])
    digest.update(b"modelDescription.xml\0" + model_description.encode("utf-8"))
    return "{" + str(uuid.uuid5(GUID_NAMESPACE, digest.hexdigest())) + "}"


_REAL_VARIABLE = re.compile(r'(<ScalarVariable\s[^>]*?\bname="([^"]*)"[^>]*>\s*<Real\b[^>]*?\sstart=")([^"]*)(")')


def exact_real_starts(text: str, defaults: dict[str, float], fmu) -> str:
    """FMI 2.0 modelDescription ``text`` with each Real's start value written as ``repr`` of
    its default in ``defaults`` (name -> float): the shortest text that parses back to it."""
    def exact(match: re.Match) -> str:
        name = match.group(2)
        if name not in defaults:
            raise ValueError(f"{fmu}: Real {name} has a start value but the slave has no Real of that name")
        value = float(defaults[name])
        if not math.isfinite(value):
            raise ValueError(f"{fmu}: Real {name} has the default {value!r}: not a start value")
        if abs(float(match.group(3)) - value) > 1e-15 * max(1.0, abs(value)):
            raise ValueError(f"{fmu}: Real {name}: start {match.group(3)} is not the slave's default {value!r}")
        return match.group(1) + repr(value) + match.group(4)

    return _REAL_VARIABLE.sub(exact, text)


def make_reproducible(fmu: Path, out_path: Path, fmi_version: int = 2, real_starts=None) -> Path:
    """Rewrite the pythonfmu (FMI 2.0) or pythonfmu3 (FMI 3.0) FMU ``fmu`` to ``out_path``
    (see the module docstring); ``real_starts`` (FMI 2.0, name -> float): the Real start
    values to write exactly (:func:`exact_real_starts`)."""
    if fmi_version == 2:
        import pythonfmu as library
    else:
        import pythonfmu3 as library
    label = f"{library.__name__} {library.__version__}"
    identifier = _ID_ATTRIBUTE[fmi_version]

    with zipfile.ZipFile(fmu) as zf:
        members = {info.filename: zf.read(info) for info in zf.infolist()
                   if not info.is_dir() and "__pycache__" not in info.filename.split("/")}
    text = members.pop("modelDescription.xml").decode("utf-8")
    if real_starts is not None:
        text = exact_real_starts(text, real_starts, fmu)
    match = _ROOT_TAG.search(text)
    if match is None:
        raise ValueError(f"{fmu}: modelDescription.xml has no fmiModelDescription element")
    tag = match.group(0)
    for required in (identifier, "generationTool"):
        if not _attribute(required).search(tag):
            raise ValueError(f"{fmu}: modelDescription.xml has no {required} attribute "
                             f"({label} writes another layout)")
    tag = _set_attribute(tag, "generationTool", generation_tool(label))
    tag = _set_attribute(tag, "generationDateAndTime", None)
    tag = _set_attribute(tag, identifier, "")
    guid = content_guid(members, text[:match.start()] + tag + text[match.end():])
    tag = _set_attribute(tag, identifier, guid)
    epoch = source_date_epoch()
    if epoch is not None:
        tag = _set_attribute(tag, "generationDateAndTime", time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(epoch)))
    members["modelDescription.xml"] = (text[:match.start()] + tag + text[match.end():]).encode("utf-8")
    return write_zip(out_path, {name: members[name] for name in sorted(members)},
                     executable=lambda name: name.startswith("binaries/"))
