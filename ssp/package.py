"""Open any SSP 1.0 package: safe extraction, SSD reading, parameter resolution.

The reader is our own (lxml, hardened parser): fmpy.ssp.ssd.read_ssd parses
with a default parser, looks for ``ssd:LinearTransformation`` (the XSD puts it
in the ssc namespace) and resolves neither prefixes nor bindings.
"""

from __future__ import annotations

import math
import re
import shutil
import stat
import tempfile
import zipfile
import zlib
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from urllib.parse import unquote, urlparse

from ftlm_io.errors import FtlmError
from .fmi_types import SUPPORTED_FMI_VERSIONS, is_array, ssp_type
from .schema import NS, parse_xml, validate
from .units import UnitError, base_unit, conversion, read_units, same_unit
from .values import fit_value, variable_unit

__all__ = ["Connector", "Component", "Connection", "Parameter", "ParameterSet", "SSPPackage",
           "open_ssp", "read_ssv", "safe_extract", "check_fmu", "check_members", "MAX_UNPACKED_BYTES",
           "MAX_MEMBERS", "MAX_MEMBER_BYTES", "MAX_RATIO", "MAX_EXTRACTED_BYTES", "MODEL_IDENTIFIER"]

MAX_UNPACKED_BYTES = 2 * 1024 ** 3   # total size limit for an extracted package (or FMU)
MAX_MEMBERS = 10000                  # members per zip
MAX_MEMBER_BYTES = 1024 ** 3         # unpacked size of one member
MAX_RATIO = 200                      # unpacked / compressed size of one member ...
RATIO_CHECK_BYTES = 1024 ** 2        # ... checked for members larger than this (small XML compresses well)
# everything one opened package unpacks: the SSP plus every component's FMU (the master
# extracts one copy per component); checked when the package is opened, before any FMU
# is extracted, and again while extracting
MAX_EXTRACTED_BYTES = 1024 ** 3
# FMI 2.0: the modelIdentifier names the shared library and prefixes its C functions, so
# it is a C identifier; anything else (a '/', '..') would make the library path leave the FMU
MODEL_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


@dataclass
class Connector:
    name: str
    kind: str                 # input | output | parameter | calculatedParameter | inout
    type: str | None          # Real | Integer | ... (None: not declared in the SSD; taken from the FMU)
    unit: str | None = None   # the SSD's unit, else the FMU variable's


@dataclass
class Component:
    name: str
    source: str               # as written in the SSD
    fmu_path: Path            # in the extraction folder
    connectors: dict[str, Connector] = field(default_factory=dict)
    model_description: object = None   # fmpy ModelDescription
    variables: dict = field(default_factory=dict)  # name -> fmpy ScalarVariable
    unpacked_bytes: int = 0   # what extracting its FMU writes


@dataclass
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0
    units: str = ""           # "rad -> deg" when the master converts between the connectors' units
    suppress_unit_conversion: bool = False

    def __str__(self):
        return f"{self.start_element}.{self.start_connector} -> {self.end_element}.{self.end_connector}"


@dataclass
class Parameter:
    name: str
    type: str
    value: object
    unit: str | None = None


@dataclass
class ParameterSet:
    name: str
    parameters: list[Parameter]
    source: str = ""
    units: dict = field(default_factory=dict)   # the file's ssc:Units: name -> base-unit definition


def _file_error(where, msg):
    return FtlmError(f"{where}: {msg}")


def _zip_error(archive, e) -> FtlmError:
    return FtlmError(f"{archive}: corrupt or unsupported zip member: {type(e).__name__}: {e}")


# What reading a damaged or hostile zip member can raise (bad CRC, bad deflate data,
# truncated file, unsupported compression, encryption): all reported as one FtlmError.
_ZIP_READ_ERRORS = (zipfile.BadZipFile, zlib.error, EOFError, OSError, NotImplementedError, RuntimeError)


def check_members(zf: zipfile.ZipFile, archive, max_bytes: int = MAX_UNPACKED_BYTES) -> list[zipfile.ZipInfo]:
    """The members of an open zip, after rejecting traversal, absolute paths, symlinks,
    duplicates, too many members, members over MAX_MEMBER_BYTES, a compression ratio
    over MAX_RATIO (zip bomb) and a total over ``max_bytes``. Nothing is extracted."""
    infos = zf.infolist()
    if len(infos) > MAX_MEMBERS:
        raise FtlmError(f"{archive}: too many members ({len(infos)} > {MAX_MEMBERS})")
    seen = set()
    total = 0
    for info in infos:
        name = info.filename
        if "\\" in name or name.startswith("/") or (len(name) > 1 and name[1] == ":"):
            raise FtlmError(f"{archive}: member {name!r}: absolute or non-POSIX path rejected")
        if "\0" in name:
            raise FtlmError(f"{archive}: member {name!r}: NUL in the name rejected")
        parts = PurePosixPath(name).parts
        if any(p == ".." for p in parts):
            raise FtlmError(f"{archive}: member {name!r}: path traversal rejected")
        mode = info.external_attr >> 16
        if stat.S_ISLNK(mode):
            raise FtlmError(f"{archive}: member {name!r}: symbolic links are not allowed")
        key = "/".join(parts).rstrip("/").lower()
        if key in seen:
            raise FtlmError(f"{archive}: duplicate member {name!r}")
        seen.add(key)
        if info.file_size > MAX_MEMBER_BYTES:
            raise FtlmError(f"{archive}: member {name!r}: unpacked size {info.file_size} bytes exceeds the "
                            f"limit of {MAX_MEMBER_BYTES} bytes")
        if info.file_size > RATIO_CHECK_BYTES and info.file_size > MAX_RATIO * max(info.compress_size, 1):
            raise FtlmError(f"{archive}: member {name!r}: compression ratio "
                            f"{info.file_size / max(info.compress_size, 1):.0f}:1 exceeds {MAX_RATIO}:1 "
                            "(zip bomb?)")
        total += info.file_size
        if total > max_bytes:
            raise FtlmError(f"{archive}: unpacked size exceeds {max_bytes} bytes")
    return infos


def read_member(zf: zipfile.ZipFile, archive, name: str, limit: int = MAX_MEMBER_BYTES) -> bytes:
    """One member's bytes (at most ``limit``, whatever its header says); FtlmError if damaged."""
    try:
        with zf.open(name) as src:
            data = src.read(limit + 1)
    except KeyError:
        raise FtlmError(f"{archive}: no {name} in the archive") from None
    except _ZIP_READ_ERRORS as e:
        raise _zip_error(archive, e) from None
    if len(data) > limit:
        raise FtlmError(f"{archive}: member {name!r} larger than {limit} bytes")
    return data


def safe_extract(archive: Path, dest: Path, max_bytes: int = MAX_UNPACKED_BYTES, only=None) -> int:
    """Extract a zip, rejecting traversal, absolute paths, symlinks, duplicates, bombs.

    Used for the SSP and for every FMU in it (ftlm_cosim.master), instead of
    fmpy.extract, which checks only for backslashes, drive letters and a
    leading slash and has no size limit.  The caller removes ``dest``
    (also on error). ``only``: a predicate on member names; the others are
    checked like every member but not written. Returns the number of bytes written.
    """
    try:
        zf = zipfile.ZipFile(archive)
    except (zipfile.BadZipFile, OSError) as e:
        raise FtlmError(f"{archive}: not a valid zip file: {e}") from None
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    root = dest.resolve()
    total = 0
    with zf:
        infos = check_members(zf, archive, max_bytes)
        for info in infos:
            if only is not None and not only(info.filename):
                continue
            target = dest.joinpath(*PurePosixPath(info.filename).parts)
            if not target.resolve().is_relative_to(root):
                raise FtlmError(f"{archive}: member {info.filename!r}: path escapes the package")
            if info.is_dir():
                target.mkdir(parents=True, exist_ok=True)
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            written = 0
            try:
                with zf.open(info) as src, open(target, "wb") as out:
                    while chunk := src.read(1 << 20):
                        written += len(chunk)
                        if written > info.file_size:
                            raise FtlmError(f"{archive}: member {info.filename!r} larger than declared")
                        out.write(chunk)
            except FtlmError:
                raise
            except _ZIP_READ_ERRORS as e:
                raise _zip_error(archive, e) from None
            total += written
    return total


def check_fmu(fmu: Path, where: str) -> tuple[int, set[str]]:
    """Vet an FMU zip before fmpy reads it: member checks as for the SSP, and its
    modelDescription.xml parsed with the hardened parser (no DOCTYPE, no entities)
    and checked to be FMI 2.0 or 3.0 (fmpy fails on others with a bare KeyError).
    Returns (unpacked size in bytes, member names)."""
    try:
        zf = zipfile.ZipFile(fmu)
    except (zipfile.BadZipFile, OSError) as e:
        raise FtlmError(f"{where}: {fmu.name} is not a valid FMU (zip) file: {e}") from None
    with zf:
        infos = check_members(zf, f"{where}: {fmu.name}")
        data = read_member(zf, f"{where}: {fmu.name}", "modelDescription.xml")
    root = parse_xml(data, f"{where}: {fmu.name}:modelDescription.xml").getroot()
    version = root.get("fmiVersion")
    if root.tag != "fmiModelDescription" or version not in SUPPORTED_FMI_VERSIONS:
        raise FtlmError(f"{where}: {fmu.name} is not an FMI 2.0 or 3.0 FMU (fmiVersion {version!r}, root element "
                        f"<{etree_name(root.tag)}>): only FMI 2.0 and 3.0 co-simulation FMUs are supported")
    if version == "2.0":
        _check_model_structure(root, f"{where}: {fmu.name}:modelDescription.xml")
    else:
        _check_model_structure3(root, f"{where}: {fmu.name}:modelDescription.xml")
    return sum(i.file_size for i in infos), {i.filename for i in infos}


def _check_model_structure(root, where: str) -> None:
    """Every index in ModelStructure names a ScalarVariable (1-based): fmpy and the master
    index Python lists with them, where 0 and -1 would wrap around to the last variable."""
    count = len(root.findall("ModelVariables/ScalarVariable"))
    for section in ("Outputs", "Derivatives", "InitialUnknowns"):
        for unknown in root.findall(f"ModelStructure/{section}/Unknown"):
            items = [("index", unknown.get("index"))]
            items += [("dependency", text) for text in (unknown.get("dependencies") or "").split()]
            for what, text in items:
                if text is None or not text.isdigit() or not 1 <= int(text) <= count:
                    raise FtlmError(f"{where}: ModelStructure/{section}/Unknown {what} {text!r} is not an index "
                                    f"of ModelVariables (1..{count})")


def _check_model_structure3(root, where: str) -> None:
    """FMI 3.0: every value reference in ModelStructure names a variable (the master looks
    outputs and their dependencies up by value reference)."""
    variables = root.find("ModelVariables")
    known = {v.get("valueReference") for v in (variables if variables is not None else ())}
    for unknown in root.findall("ModelStructure/*"):
        items = [("valueReference", unknown.get("valueReference"))]
        items += [("dependency", text) for text in (unknown.get("dependencies") or "").split()]
        for what, text in items:
            if text is None or not text.isdigit() or text not in known:
                raise FtlmError(f"{where}: ModelStructure/{etree_name(unknown.tag)} {what} {text!r} is not the "
                                "value reference of a variable")


def etree_name(tag) -> str:
    return str(tag).rpartition("}")[2]


def check_model_identifier(md, members: set[str], where: str) -> str:
    """The FMU's co-simulation modelIdentifier, if it names a library inside the FMU."""
    from fmpy import platform, platform_tuple, sharedLibraryExtension

    identifier = md.coSimulation.modelIdentifier
    if not isinstance(identifier, str) or not MODEL_IDENTIFIER.fullmatch(identifier):
        raise FtlmError(f"{where}: modelIdentifier {identifier!r} is not a C identifier (FMI 2.0, 3.0): "
                        "it would name a library path outside the FMU")
    if md.fmiVersion.startswith("3."):
        platform = platform_tuple   # FMI 3.0 binary folders: x86_64-linux, ...
    library = f"binaries/{platform}/{identifier}{sharedLibraryExtension}"
    if library not in members:
        raise FtlmError(f"{where}: the FMU has no {library} (modelIdentifier {identifier!r}, platform {platform})")
    return identifier


def _convert(vtype: str, literal: str | None, where: str):
    if literal is None:
        raise FtlmError(f"{where}: missing value")
    try:
        if vtype == "Real":
            return float(literal)   # INF and NaN are xs:double; the FMU refuses them by name
        if vtype in ("Integer", "Enumeration"):
            return int(literal)
        if vtype == "Boolean":
            if literal in ("true", "1"):
                return True
            if literal in ("false", "0"):
                return False
            raise ValueError(literal)
        if vtype == "String":
            return literal
    except ValueError:
        raise FtlmError(f"{where}: invalid {vtype} value {literal!r}") from None
    raise FtlmError(f"{where}: parameter type {vtype} is not supported")


def _parameter_set(root, where: str) -> ParameterSet:
    ps = ParameterSet(name=root.get("name", ""), parameters=[], source=where,
                      units=read_units(root.find("ssv:Units", NS), NS))
    seen: dict[str, int | None] = {}
    for p in root.findall("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        if name in seen:   # which of two values was meant is not ours to guess
            raise FtlmError(f"{where}: parameter {name} is given twice (lines {seen[name]} and {p.sourceline}): "
                            "keep one")
        seen[name] = p.sourceline
        for vtype in _TYPES:
            e = p.find(f"ssv:{vtype}", NS)
            if e is not None:
                pw = f"{where}: parameter {name}"
                ps.parameters.append(Parameter(name, vtype, _convert(vtype, e.get("value"), pw), e.get("unit")))
                break
        else:
            raise FtlmError(f"{where}: parameter {name}: no value element")
    return ps


def read_ssv(path) -> ParameterSet:
    """Read and validate a standalone .ssv file."""
    path = Path(path)
    if not path.is_file():
        raise FtlmError(f"{path}: parameter file not found")
    tree = validate(path, "ssv", str(path))
    return _parameter_set(tree.getroot(), str(path))


def _resolve_uri(base_dir: Path, root: Path, uri: str, where: str) -> Path:
    parsed = urlparse(uri)
    if parsed.scheme not in ("", "file") or parsed.netloc:
        raise FtlmError(f"{where}: only relative URIs inside the package are supported: {uri!r}")
    rel = unquote(parsed.path)
    if rel.startswith("/") or "\\" in rel:
        raise FtlmError(f"{where}: absolute path {uri!r} not allowed")
    p = (base_dir / rel).resolve()
    if not p.is_relative_to(root.resolve()):
        raise FtlmError(f"{where}: {uri!r} points outside the package")
    if not p.is_file():
        raise FtlmError(f"{where}: missing resource {uri!r}")
    return p


class SSPPackage:
    """An opened SSP: extracted into a temporary folder (removed by close())."""

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_file():
            raise FtlmError(f"{self.path}: SSP file not found")
        self._tmp = tempfile.mkdtemp(prefix="ftlm-ssp-")
        self.root = Path(self._tmp)
        try:
            self._extracted = safe_extract(self.path, self.root, min(MAX_UNPACKED_BYTES, MAX_EXTRACTED_BYTES))
            self._read()
        except BaseException:
            self.close()
            raise

    def extract_component(self, name: str, dest: Path, binaries: str | None = None) -> Path:
        """Extract component ``name``'s FMU into ``dest`` (our safe_extract), within what is left
        of the package's MAX_EXTRACTED_BYTES; the folder is removed with the package.

        ``binaries`` (a platform folder such as ``linux64``): extract only what running the FMU
        needs, its modelDescription.xml, ``binaries/<binaries>/`` and ``resources/`` (the only
        folder an FMU may read at run time): no sources, documentation or other platforms'
        libraries to write and remove again (every member is still checked)."""
        comp = self.components[name]
        left = MAX_EXTRACTED_BYTES - self._extracted
        if comp.unpacked_bytes > left:
            raise FtlmError(f"{self.path.name}: component {name}: extracting {comp.source} would pass the "
                            f"limit of {MAX_EXTRACTED_BYTES} bytes unpacked for the whole package")
        only = None
        if binaries is not None:
            prefixes = (f"binaries/{binaries}/", "resources/")
            only = lambda member: member == "modelDescription.xml" or member.startswith(prefixes)  # noqa: E731
        self._extracted += safe_extract(comp.fmu_path, dest, left, only)
        return Path(dest)

    # -- context manager ------------------------------------------------------------------
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        if getattr(self, "_tmp", None):
            shutil.rmtree(self._tmp, ignore_errors=True)
            self._tmp = None

    # -- reading --------------------------------------------------------------------------
    def _read(self):
        from fmpy import read_model_description

        ssd_path = self.root / "SystemStructure.ssd"
        where = f"{self.path.name}:SystemStructure.ssd"
        if not ssd_path.is_file():
            raise FtlmError(f"{self.path}: no SystemStructure.ssd in the package")
        tree = validate(ssd_path, "ssd", where)
        root = tree.getroot()
        self.name = root.get("name")
        system = root.find("ssd:System", NS)
        self.system_name = system.get("name")
        self.components: dict[str, Component] = {}
        self.connections: list[Connection] = []
        self.units = read_units(root.find("ssd:Units", NS), NS)

        if system.find("ssd:Elements/ssd:System", NS) is not None:
            raise FtlmError(f"{where}: nested systems are not supported (system {self.system_name})")
        if system.find("ssd:Elements/ssd:SignalDictionaryReference", NS) is not None:
            raise FtlmError(f"{where}: signal dictionaries are not supported (system {self.system_name})")

        read: dict[Path, tuple] = {}   # FMU file -> (model description, unpacked size): one read per file
        self.unpacked_bytes = self._extracted
        for c in system.findall("ssd:Elements/ssd:Component", NS):
            name = c.get("name")
            cw = f"{where}: component {name}"
            if name in self.components:
                raise FtlmError(f"{cw}: duplicate component name")
            ctype = c.get("type", "application/x-fmu-sharedlibrary")
            if ctype != "application/x-fmu-sharedlibrary":
                raise FtlmError(f"{cw}: component type {ctype!r} not supported (FMUs only)")
            fmu = _resolve_uri(self.root, self.root, c.get("source"), cw)
            if fmu not in read:
                size, members = check_fmu(fmu, cw)
                try:
                    md = read_model_description(str(fmu), validate=False)
                except Exception as e:
                    raise FtlmError(f"{cw}: cannot read modelDescription of {c.get('source')}: "
                                    f"{type(e).__name__}: {e}") from None
                if md.fmiVersion not in SUPPORTED_FMI_VERSIONS or md.coSimulation is None:
                    raise FtlmError(f"{cw}: {c.get('source')} is not an FMI 2.0 or 3.0 co-simulation FMU")
                check_model_identifier(md, members, cw)
                read[fmu] = (md, size)
            md, size = read[fmu]
            # the master extracts one copy of the FMU per component: the sum is what opening
            # this package for a run unpacks, refused before anything is extracted
            self.unpacked_bytes += size
            if self.unpacked_bytes > MAX_EXTRACTED_BYTES:
                count = len(system.findall("ssd:Elements/ssd:Component", NS))
                raise FtlmError(f"{where}: its {count} components would unpack more than "
                                f"{MAX_EXTRACTED_BYTES} bytes in all (limit reached at component {name}, "
                                f"{len(self.components) + 1} of {count})")
            comp = Component(name, c.get("source"), fmu, model_description=md,
                             variables={v.name: v for v in md.modelVariables}, unpacked_bytes=size)
            for k in c.findall("ssd:Connectors/ssd:Connector", NS):
                cname, kind = k.get("name"), k.get("kind")
                if cname in comp.connectors:
                    raise FtlmError(f"{cw}: duplicate connector {cname}")
                comp.connectors[cname] = self._connector(comp, k, cw)
            self.components[name] = comp

        # system connectors act as pass-through nodes: resolve chains to component->component
        sys_conns = {k.get("name"): k.get("kind") for k in system.findall("ssd:Connectors/ssd:Connector", NS)}
        raw = []
        for c in system.findall("ssd:Connections/ssd:Connection", NS):
            se, sc, ee, ec = c.get("startElement"), c.get("startConnector"), c.get("endElement"), c.get("endConnector")
            lt = c.find("ssc:LinearTransformation", NS)
            factor = float(lt.get("factor", 1.0)) if lt is not None else 1.0
            offset = float(lt.get("offset", 0.0)) if lt is not None else 0.0
            if not (math.isfinite(factor) and math.isfinite(offset)):
                raise FtlmError(f"{where}: connection {se or self.system_name}.{sc} -> {ee or self.system_name}.{ec}: "
                                f"LinearTransformation factor {factor!r} / offset {offset!r} must be finite")
            for elem, conn in ((se, sc), (ee, ec)):
                label = f"{se or self.system_name}.{sc} -> {ee or self.system_name}.{ec}"
                if elem is None:
                    if conn not in sys_conns:
                        raise FtlmError(f"{where}: connection {label}: system has no connector {conn!r}")
                elif elem not in self.components:
                    raise FtlmError(f"{where}: connection {label}: no component {elem!r}")
                elif conn not in self.components[elem].connectors:
                    raise FtlmError(f"{where}: connection {label}: component {elem} has no connector {conn!r}")
            if c.find("ssc:BooleanMappingTransformation", NS) is not None or \
                    c.find("ssc:IntegerMappingTransformation", NS) is not None or \
                    c.find("ssc:EnumerationMappingTransformation", NS) is not None:
                raise FtlmError(f"{where}: connection {se}.{sc} -> {ee}.{ec}: mapping transformations not supported")
            suppress = c.get("suppressUnitConversion", "false") in ("true", "1")
            raw.append(Connection(se, sc, ee, ec, factor, offset, suppress_unit_conversion=suppress))
        into_sys = {c.end_connector: c for c in raw if c.end_element is None}
        for c in raw:
            if c.end_element is None:
                continue
            if c.start_element is None:
                src = into_sys.get(c.start_connector)
                if src is None:
                    continue  # an unconnected system input: left at the FMU's start value
                c = Connection(src.start_element, src.start_connector, c.end_element, c.end_connector,
                               src.factor * c.factor, src.offset * c.factor + c.offset,
                               suppress_unit_conversion=src.suppress_unit_conversion or c.suppress_unit_conversion)
                if c.start_element is None:
                    continue
            self._check_connection(c, where)
            self.connections.append(c)
        ends = {}
        for c in self.connections:
            key = (c.end_element, c.end_connector)
            if key in ends:
                raise FtlmError(f"{where}: input {c.end_element}.{c.end_connector} is driven by two connections")
            ends[key] = c

        # default experiment and step size annotations
        self.start_time, self.stop_time, self.step_size = 0.0, None, None
        self.step_size_source = None
        de = root.find("ssd:DefaultExperiment", NS)
        if de is not None:
            self.start_time = float(de.get("startTime", 0.0))
            self.stop_time = float(de.get("stopTime")) if de.get("stopTime") is not None else None
        self._read_step_size(root, system)
        for label, value in (("DefaultExperiment startTime", self.start_time),
                             ("DefaultExperiment stopTime", self.stop_time),
                             (f"{self.step_size_source} step size", self.step_size)):
            if value is not None and not math.isfinite(value):
                raise FtlmError(f"{where}: {label} {value!r} is not a finite number")
        if self.step_size is not None and not self.step_size > 0:
            raise FtlmError(f"{where}: {self.step_size_source} step size {self.step_size!r} must be > 0")
        if self.stop_time is not None and not self.stop_time > self.start_time:
            raise FtlmError(f"{where}: DefaultExperiment stopTime {self.stop_time!r} must be greater than "
                            f"startTime {self.start_time!r}")

        # parameter bindings: component level first, then system level (system wins, SSP 1.0)
        self.parameter_values: dict[tuple[str, str], Parameter] = {}
        self.bound_sets: list[str] = []
        for c in system.findall("ssd:Elements/ssd:Component", NS):
            self._apply_bindings(c, self.components[c.get("name")], where)
        component_sets = list(self.bound_sets)
        self._apply_bindings(system, None, where)
        # the set(s) this SSD runs: the system-level ones (they win), else the component-level ones
        self.default_sets: list[str] = list(dict.fromkeys(self.bound_sets[len(component_sets):] or component_sets))

        # parameter sets shipped in the package (for --parameters NAME)
        self.available_sets: dict[str, Path] = {}
        for p in sorted(self.root.rglob("*.ssv")):
            self.available_sets[p.stem] = p

    def _connector(self, comp: Component, k, cw: str) -> Connector:
        """One SSD connector of ``comp``, checked against its FMU variable (kind, type, unit)."""
        cname, kind = k.get("name"), k.get("kind")
        vtype, unit = None, None
        for t in _TYPES:
            e = k.find(f"ssc:{t}", NS)
            if e is not None:
                vtype, unit = t, e.get("unit")
                break
        var = comp.variables.get(cname)
        if var is None:
            raise FtlmError(f"{cw}: connector {cname}: the FMU has no variable {cname!r}")
        if is_array(var):
            raise FtlmError(f"{cw}: connector {cname}: {cname} is an FMI 3.0 array variable "
                            "(SSP 1.0 connectors are scalars)")
        if vtype is None:
            vtype = ssp_type(var)
        elif vtype != ssp_type(var):
            raise FtlmError(f"{cw}: connector {cname}: type mismatch: SSD says {vtype}, FMU says {var.type}")
        # SSP 1.0 / FMI 2.0: the connector's kind must match the variable's causality
        if kind not in ("input", "output", "parameter", "calculatedParameter"):
            raise FtlmError(f"{cw}: connector {cname}: kind {kind!r} is not supported "
                            "(input, output, parameter, calculatedParameter)")
        if var.causality != kind:
            raise FtlmError(f"{cw}: connector {cname} is {kind} but the FMU variable has causality {var.causality}")
        fmu_unit = variable_unit(var)
        if unit is not None and fmu_unit is not None and unit != fmu_unit and not same_unit(
                self.unit_definition(unit, comp), self.unit_definition(fmu_unit, comp)):
            raise FtlmError(f"{cw}: connector {cname}: SSD unit {unit!r} contradicts the FMU's unit {fmu_unit!r}")
        return Connector(cname, kind, vtype, unit if unit is not None else fmu_unit)

    def unit_definition(self, name: str, component: Component | None = None) -> dict | None:
        """A unit's base-unit definition: the SSD's ssd:Units, else the FMU's, else our table."""
        if name in self.units:
            return self.units[name]
        return base_unit(name, component.model_description if component is not None else None)

    def _check_connection(self, c: Connection, where):
        a = self.components[c.start_element].connectors[c.start_connector]
        b = self.components[c.end_element].connectors[c.end_connector]
        if (a.kind, b.kind) != ("output", "input"):
            raise FtlmError(f"{where}: connection {c}: must go from an output to an input "
                            f"(got {a.kind} -> {b.kind}; parameter connections are not supported)")
        if a.type != b.type:
            raise FtlmError(f"{where}: connection {c}: type mismatch ({a.type} -> {b.type})")
        if (c.factor != 1.0 or c.offset != 0.0) and a.type not in ("Real", "Integer"):
            raise FtlmError(f"{where}: connection {c}: linear transformation on a {a.type} connection")
        if a.type == "Real" and a.unit and b.unit and a.unit != b.unit and not c.suppress_unit_conversion:
            # SSP 1.0: units are converted, then the LinearTransformation applies
            try:
                factor, offset = conversion(a.unit, self.unit_definition(a.unit, self.components[c.start_element]),
                                            b.unit, self.unit_definition(b.unit, self.components[c.end_element]))
            except UnitError as e:
                raise FtlmError(f"{where}: connection {c}: {e} (suppressUnitConversion=\"true\" connects "
                                "them without conversion)") from None
            if (factor, offset) != (1.0, 0.0):
                c.factor, c.offset = c.factor * factor, c.factor * offset + c.offset
                c.units = f"{a.unit} -> {b.unit}"

    def _read_step_size(self, root, system):
        from .writer import OMS_NS, OSP_NS, OSP_ANNOTATION_TYPE, OMS_ANNOTATION_TYPE

        for ann in root.findall("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") == OSP_ANNOTATION_TYPE:
                for fs in ann.iter(f"{{{OSP_NS}}}FixedStepAlgorithm"):
                    if fs.get("baseStepSize"):
                        self.step_size = float(fs.get("baseStepSize"))
                        self.step_size_source = "osp:FixedStepAlgorithm"
                        return
        for ann in system.findall("ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") == OMS_ANNOTATION_TYPE:
                for fs in ann.iter(f"{{{OMS_NS}}}FixedStepMaster"):
                    if fs.get("stepSize"):
                        self.step_size = float(fs.get("stepSize"))
                        self.step_size_source = "oms:FixedStepMaster"
                        return

    def _apply_bindings(self, element, component: Component | None, where):
        label = f"component {component.name}" if component else f"system {self.system_name}"
        for i, b in enumerate(element.findall("ssd:ParameterBindings/ssd:ParameterBinding", NS)):
            bw = f"{where}: {label}: ParameterBinding {i + 1}"
            btype = b.get("type", "application/x-ssp-parameter-set")
            if btype != "application/x-ssp-parameter-set":
                raise FtlmError(f"{bw}: parameter source type {btype!r} not supported")
            if b.find("ssd:ParameterMapping", NS) is not None:
                raise FtlmError(f"{bw}: ParameterMapping is not supported")
            prefix = b.get("prefix", "")
            src = b.get("source")
            if src is not None:
                if b.get("sourceBase", "SSD") != "SSD":
                    raise FtlmError(f"{bw}: sourceBase='component' is not supported")
                path = _resolve_uri(self.root, self.root, src, bw)
                tree = validate(path, "ssv", f"{self.path.name}:{src}")
                ps = _parameter_set(tree.getroot(), f"{self.path.name}:{src}")
            else:
                inline = b.find("ssd:ParameterValues/ssv:ParameterSet", NS)
                if inline is None:
                    raise FtlmError(f"{bw}: neither source nor inline ParameterValues")
                validate(_standalone(inline), "ssv", f"{bw} (inline ParameterSet)")
                ps = _parameter_set(inline, bw)
            self.bound_sets.append(ps.name or (src or "inline"))
            for p in ps.parameters:
                full = prefix + p.name
                key = self.resolve_parameter(full, component, f"{bw}: parameter {p.name}")
                self.parameter_values[key] = self.fit_parameter(key, p, ps, f"{ps.source}: parameter {p.name}")

    def resolve_parameter(self, name: str, component: Component | None = None, where: str = "") -> tuple[str, str]:
        """Map a parameter name to (component, variable).

        At component level the name is the FMU variable name; at system level it is
        ``element.variable`` (hierarchical name, SSP 1.0).  Stricter than the standard
        (which ignores unmatched names): an unknown name is an error.
        """
        if component is not None:
            if name not in component.variables:
                raise FtlmError(f"{where or name}: component {component.name} has no variable {name!r}")
            return component.name, name
        comp, sep, var = name.partition(".")
        if not sep or comp not in self.components:
            raise FtlmError(f"{where or name}: {name!r} is not 'component.variable' with a component of "
                            f"system {self.system_name} ({', '.join(self.components)})")
        if var not in self.components[comp].variables:
            raise FtlmError(f"{where or name}: component {comp} has no variable {var!r}")
        return comp, var

    def parameter_set_values(self, selection) -> dict[tuple[str, str], Parameter]:
        """Values of a parameter set given by name (a .ssv in the package) or by path (system-level names)."""
        if selection is None:
            return {}
        p = Path(str(selection))
        if str(selection) in self.available_sets and not (p.suffix == ".ssv" and p.is_file()):
            path = self.available_sets[str(selection)]
            ps = read_ssv(path)
            label = f"{self.path.name}:{path.relative_to(self.root).as_posix()}"
        elif p.is_file():
            ps = read_ssv(p)
            label = str(p)
        else:
            names = ", ".join(self.available_sets) or "none"
            raise FtlmError(f"parameter set {selection!r}: neither a set in {self.path.name} ({names}) nor a .ssv file")
        out = {}
        for prm in ps.parameters:
            where = f"{label}: parameter {prm.name}"
            key = self.resolve_parameter(prm.name, None, where)
            out[key] = self.fit_parameter(key, prm, ps, where)
        return out

    def fit_parameter(self, key: tuple[str, str], prm: Parameter, ps: ParameterSet, where: str) -> Parameter:
        """``prm`` with its value checked against (and converted to) the variable's type and unit."""
        comp = self.components[key[0]]
        var = comp.variables[key[1]]
        units = {**self.units, **ps.units}
        value = fit_value(var, prm.value, where, unit=prm.unit, units=units, model_description=comp.model_description)
        return Parameter(prm.name, ssp_type(var), value, variable_unit(var) if prm.unit is not None else prm.unit)


def _standalone(element):
    from lxml import etree

    return etree.fromstring(etree.tostring(element))


def open_ssp(path) -> SSPPackage:
    return SSPPackage(path)
