"""Build the product: every FMU, then every SSP system that ships them."""
from __future__ import annotations

from pathlib import Path

from . import systems
from .writer import build_ssp


def build_all(out_dir: Path) -> dict[str, Path]:
    """Write ``out_dir/fmus/*.fmu`` and ``out_dir/<System>.ssp``; name -> path."""
    from fmu_src.build import build_fmus

    out_dir = Path(out_dir)
    products = dict(build_fmus(out_dir / "fmus"))
    for system in systems.SYSTEMS.values():
        products[system.name] = build_ssp(system, out_dir / "fmus", out_dir / f"{system.name}.ssp")
    return products
