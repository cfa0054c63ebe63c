"""Build the product: every FMU, as FMI 2.0 and FMI 3.0, then every SSP system that ships them."""
from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from . import parameter_sets, systems
from ftlm_io.atomic import check_folder, locked
from ftlm_io.errors import FtlmError
from ssp.writer import build_ssp

FMI_VERSIONS = (2, 3)
# where each FMI version's FMUs go, under the output folder (the same file names in both)
FMU_FOLDERS = {2: "fmus", 3: "fmus3"}


def product_key(model: str, fmi_version: int) -> str:
    """The name of an FMU in build_all's result: the model name (FMI 2.0), ``fmi3:<model>``."""
    return model if fmi_version == 2 else f"fmi3:{model}"


def build_all(out_dir: Path, cross_check: bool = False, fmi_versions=FMI_VERSIONS) -> dict[str, Path]:
    """Write ``out_dir/fmus/*.fmu`` (FMI 2.0) and ``out_dir/fmus3/*.fmu`` (FMI 3.0; pythonfmu and
    native C FMUs), ``out_dir/<System>.ssp`` over the FMI 2.0 FMUs and ``out_dir/<System>_fmi3.ssp``
    over the FMI 3.0 ones; with ``cross_check``, also the FMI Cross-Check bundles under
    ``out_dir/cross-check/fmus/<version>/``. ``fmi_versions`` (2, 3 or both) selects what is built.
    Returns name -> path (``product_key`` names the FMUs).

    The native FMUs need a C compiler; on a machine without one they are left
    out with a notice, and so are the all-native SSPs (``systems.NATIVE_SYSTEMS`` and their
    FMI 3.0 twins)."""
    versions = tuple(sorted(set(fmi_versions)))
    if not versions or any(v not in FMI_VERSIONS for v in versions):
        raise FtlmError(f"build: FMI version(s) {fmi_versions!r}: choose from {FMI_VERSIONS}")
    out_dir = check_folder(out_dir, (), "build")   # a file or a link to nothing there: one line, nothing built
    with locked(out_dir, "build folder", folder=True):   # one build into a folder at a time
        return _build_all(out_dir, cross_check, versions)


def _build_all(out_dir: Path, cross_check: bool, versions: tuple[int, ...]) -> dict[str, Path]:
    from fmu_src.build import build_fmus

    from ftlm_native.build import NATIVE_MODELS, build_native_fmus, c_compiler, compiler_name, native_build_notice

    fmus: dict[int, dict[str, Path]] = {}
    for version in versions:
        folder = out_dir / FMU_FOLDERS[version]
        fmus[version] = dict(build_fmus(folder, version))
        if c_compiler():
            fmus[version].update(build_native_fmus(folder, fmi_version=version))
    if not c_compiler():
        print(f"ftlm build: skipped the native FMUs {', '.join(NATIVE_MODELS)}: no C compiler "
              f"({compiler_name()!r} not found; set CC or install gcc); so also the SSPs "
              f"{', '.join(list(systems.NATIVE_SYSTEMS) + list(systems.FMI3_NATIVE_SYSTEMS))}", file=sys.stderr)
    elif native_build_notice():   # a cross compiler is missing: the FMUs lack that platform
        print(native_build_notice(), file=sys.stderr)
    products = {product_key(m, v): p for v in versions for m, p in fmus[v].items()}
    ssps: dict[int, dict[str, Path]] = {}
    for version in versions:
        specs = dict(systems.SYSTEMS if version == 2 else systems.FMI3_SYSTEMS)
        if c_compiler():
            specs.update(systems.NATIVE_SYSTEMS if version == 2 else systems.FMI3_NATIVE_SYSTEMS)
        ssps[version] = {
            spec.name: build_ssp(spec, out_dir / FMU_FOLDERS[version], out_dir / f"{spec.name}.ssp",
                                 parameter_sets.SSP_PARAMETER_SETS, parameter_sets.DESCRIPTIONS,
                                 default_set=systems.DEFAULT_SET)
            for spec in specs.values()}
        products.update(ssps[version])
    if cross_check:
        if not c_compiler():
            raise FtlmError("build --cross-check: the native FMUs' bundles need a C compiler (set CC or install gcc)")
        from .crosscheck import write_bundles
        from .interop import NATIVE_PLANT_MAP, RIGID_ARM_MAP
        from ssp.replace import replace_component

        # the bundles run the default set only: parameters of the other sets that these plants
        # lack (the rig's sensor settings) are dropped without a warning
        def quiet(_message):
            pass

        for version in versions:
            # FTLM, FTLM_PSF -> the SSP of this version (FTLM.ssp or FTLM_fmi3.ssp, ...)
            system = {name.removesuffix("_fmi3"): path for name, path in ssps[version].items()}
            with tempfile.TemporaryDirectory(prefix="ftlm-cross-check-") as tmp:
                # bundles are recorded at the FMUs' default parameters (they refuse other values):
                # the default binding is generated from them, whatever they become, so the SSPs
                # are used as built
                # native model -> (an SSP with it in a component's place, that component)
                swaps = {"FTLMPlantNative": ("FTLM", "plant", NATIVE_PLANT_MAP),
                         "RigidArm2": ("FTLM", "plant", RIGID_ARM_MAP),
                         "ReferenceNative": ("FTLM", "reference", {}),
                         "FixedTimeControllerNative": ("FTLM", "controller", {}),
                         "PSFControllerNative": ("FTLM_PSF", "controller", {})}
                replaced = {model: (replace_component(system[name], component, fmus[version][model], mapping,
                                                      Path(tmp) / f"{name}_{model}.ssp", warn=quiet), component)
                            for model, (name, component, mapping) in swaps.items()}
                bundles = write_bundles(out_dir / "cross-check", fmus[version], system, replaced,
                                        fmi_version=version)
            products.update({f"cross-check:{product_key(m, version)}": p for m, p in bundles.items()})
    return products
