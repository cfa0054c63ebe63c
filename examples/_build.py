"""Where the examples find the FMUs and SSPs: $FTLM_BUILD_DIR, else ./build (built there with
``ftlm build`` the first time, about 5-30 s)."""
import os
from pathlib import Path


def build_dir() -> Path:
    folder = Path(os.environ.get("FTLM_BUILD_DIR", "build"))
    if not (folder / "FTLM_PSF_native.ssp").is_file():
        from ftlm.build import build_all

        print(f"building the FMUs and SSPs into {folder} (ftlm build)")
        build_all(folder)
    return folder
