"""The optional packages of the extras: import one, or say which extra installs it.

Every module that needs an optional package (matplotlib, dask, scikit-fem, gmsh, pymoo ...)
imports it through :func:`require`, so the message a user sees without it is spelled one way:
what needs the package, the install command ``pip install "cpm3prc[EXTRA]"``, and the import's
own error (which names a missing system library, e.g. gmsh's).
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["require"]


def require(module: str, extra: str, what: str, *, package: str | None = None) -> ModuleType:
    """Import and return ``module``, or raise an ImportError that names the extra to install.

    Parameters
    ----------
    module : str
        the dotted module name to import, e.g. ``"matplotlib.figure"``.
    extra : str
        the cpm3prc extra that installs it, e.g. ``"plot"``.
    what : str
        what needs it, the message's subject, e.g. ``"cpm3prc.plot"``.
    package : str | None
        the package as the message names it; default the top of ``module``.

    Raises
    ------
    ImportError
        ``{what} needs {package}: pip install "cpm3prc[{extra}]" (import failed: ...)``.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        name = module.partition(".")[0] if package is None else package
        raise ImportError(f'{what} needs {name}: pip install "cpm3prc[{extra}]" (import failed: {exc})') from exc
