"""What an optional feature needs, and the one line that says which extra brings it.

The core install (``pip install ftlm``) carries what building and running our FMUs and SSPs
needs (the result CSV included); Parquet result files come with ``ftlm[parquet]`` (pyarrow),
batch work on a Dask cluster with ``ftlm[batch]`` and the tests' tools with ``ftlm[test]``. A
command that needs a missing extra says so in one line instead of a traceback.
"""
from __future__ import annotations

import importlib

from .errors import FtlmError

__all__ = ["require"]


def require(module: str, extra: str, what: str):
    """Import ``module``, or fail with one line naming ``what`` needs it and the extra to install."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise FtlmError(f"{what} needs {module.split('.')[0]}, which comes with the {extra} extra: "
                        f"pip install 'ftlm[{extra}]'") from None
