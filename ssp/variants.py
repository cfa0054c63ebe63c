"""SSP 1.0 variants: several SSD files at the root of one package.

SSP 1.0, section 3 ("System Structure Package"): a package MAY hold several SSD files at
root level, each a variant of the system; ``SystemStructure.ssd`` MUST be there and is the
default variant, and tools that do not support variants MUST ignore the others. Our writer
ships one variant per parameter set, ``<set>.ssd``, binding only that set
(docs/ssp.md, "Binding layout").

* :func:`variant_names` lists the variants of a package (without the default);
* :func:`extract_variant` unpacks a package (safely) and returns the path of one variant's
  SSD, which is what libcosim's C API loads when it is given an ``.ssd`` file;
* :func:`with_default_variant` writes a copy whose default is another variant, for tools
  that read only ``SystemStructure.ssd`` (fmpy, or an importer without variant support).
"""
from __future__ import annotations

import zipfile
from pathlib import Path

from ftlm_io.errors import FtlmError
from .package import check_members, read_member, safe_extract
from .writer import DEFAULT_SSD, write_package

__all__ = ["variant_names", "root_ssd_names", "extract_variant", "with_default_variant"]


def root_ssd_names(names) -> list[str]:
    """The root-level ``.ssd`` members among ``names`` (archive order), the default first."""
    ssds = [n for n in names if "/" not in n and n.endswith(".ssd")]
    return sorted(ssds, key=lambda n: n != DEFAULT_SSD)


def _members(ssp_path) -> list[str]:
    try:
        with zipfile.ZipFile(ssp_path) as zf:
            return [i.filename for i in check_members(zf, ssp_path)]
    except (zipfile.BadZipFile, OSError) as e:
        raise FtlmError(f"{ssp_path}: not a valid zip file: {e}") from None


def variant_names(ssp_path) -> list[str]:
    """Names of the package's variants: the stems of its root-level .ssd files other than
    SystemStructure.ssd (for our packages, the names of the parameter sets)."""
    return [n[:-len(".ssd")] for n in root_ssd_names(_members(ssp_path)) if n != DEFAULT_SSD]


def _check_name(ssp_path, name: str, members: list[str]) -> str:
    file_name = f"{name}.ssd"
    if "/" in name or "\\" in name or file_name not in members:
        available = ", ".join(n[:-len(".ssd")] for n in root_ssd_names(members) if n != DEFAULT_SSD) or "none"
        raise FtlmError(f"{ssp_path}: no variant {name!r} (no {file_name} at the package root; variants: {available})")
    return file_name


def extract_variant(ssp_path, name: str, dest) -> Path:
    """Unpack ``ssp_path`` into ``dest`` and return the path of the variant SSD ``<name>.ssd``
    (resources resolve relative to it). The caller removes ``dest``."""
    file_name = _check_name(ssp_path, name, _members(ssp_path))
    safe_extract(Path(ssp_path), Path(dest))
    return Path(dest) / file_name


def with_default_variant(ssp_path, name: str, out_path) -> Path:
    """Write a copy of ``ssp_path`` to ``out_path`` whose SystemStructure.ssd is the variant
    ``<name>.ssd`` (every other member unchanged); return ``out_path``. The copy is validated
    against the SSP 1.0 XSDs and written whole or not at all, never onto ``ssp_path``."""
    from .schema import validate

    members = _members(ssp_path)
    file_name = _check_name(ssp_path, name, members)
    with zipfile.ZipFile(ssp_path) as zf:
        data = {m: read_member(zf, ssp_path, m) for m in members if not m.endswith("/")}
    data[DEFAULT_SSD] = data[file_name]
    validate(data[DEFAULT_SSD], "ssd", f"{Path(out_path).name}:{DEFAULT_SSD}")
    return write_package(Path(out_path), data, inputs=(ssp_path,))
