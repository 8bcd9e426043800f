"""Missing or broken third-party pieces: a diagnostic with an install hint (exit 2), never a crash.

Every package gnc imports lazily is listed in :data:`PACKAGES` with what it is for and how to get
it (the ``pip install`` extra that brings it, or a reinstall for a core dependency).  Code that
needs one calls :func:`require` (``require("pyarrow", "--trace FILE.parquet")``), which imports it
or raises :class:`~gnc.diagnostics.GncError` with diagnostic ``GN910``; the command line turns any
other :class:`ImportError` of a listed package into the same diagnostic
(:func:`import_error_diagnostic`), so a forgotten ``require`` still gives exit 2 and a hint, not
an internal error.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType

from gnc.diagnostics import Diagnostic, GncError


@dataclass(frozen=True, slots=True)
class Package:
    distribution: str  #: the name pip knows
    extra: str | None  #: the gnc extra that installs it; ``None`` for a core dependency
    purpose: str


PACKAGES: dict[str, Package] = {
    # top-level import name -> what it is
    "pyarrow": Package("pyarrow", "parquet", "writing Parquet traces"),
    "dask": Package("dask[distributed]", "dask", "running campaigns on a Dask cluster"),
    "distributed": Package("dask[distributed]", "dask", "running campaigns on a Dask cluster"),
    "ppl": Package("pplpy", None, "the fixpoint engine's exact polyhedra"),
    "gmpy2": Package("gmpy2", None, "the fixpoint engine's exact numbers"),
    "numba": Package("numba", "fast", "the compiled filter bank"),
    "numpy": Package("numpy", None, "the runtime and the float LP"),
    "scipy": Package("scipy", None, "the runtime and the float LP"),
    "cvxpy": Package("cvxpy", None, "the runtime's optimisation"),
    "highspy": Package("highspy", None, "the checker's float LP"),
    "clarabel": Package("clarabel", None, "the runtime's optimisation"),
    "matplotlib": Package("matplotlib", None, "plots"),
    "networkx": Package("networkx", None, "the temporal network"),
    "jinja2": Package("jinja2", None, "the code-generating backends"),
    "lark": Package("lark", None, "the parsers"),
    "interegular": Package("lark[interegular]", None, "the parsers"),
}


def hint(top: str) -> str:
    pkg = PACKAGES.get(top)
    if pkg is None:
        return f"install the Python package '{top}'"
    if pkg.extra is not None:
        return f"pip install 'gnc[{pkg.extra}]' (or: pip install '{pkg.distribution}')"
    return (f"'{pkg.distribution}' is a dependency of gnc: reinstall it "
            f"(pip install --force-reinstall '{pkg.distribution}')")


def missing(top: str, feature: str, exc: BaseException | None = None) -> GncError:
    """The ``GN910`` diagnostic for package ``top`` (import name), needed by ``feature``."""
    pkg = PACKAGES.get(top)
    what = pkg.distribution if pkg else top
    gone = exc is None or (isinstance(exc, ModuleNotFoundError)
                           and (exc.name or top).split(".")[0] == top)
    state = "is not installed" if gone else "is installed but cannot be imported"
    first = str(exc).splitlines()[0] if exc is not None and str(exc) else ""
    detail = f" ({first})" if first and not gone else ""
    return GncError(Diagnostic("GN910", f"{feature} needs the package '{what}', which {state}{detail}",
                               help=hint(top)))


def require(module: str, feature: str) -> ModuleType:
    """Import ``module`` (``"pyarrow.parquet"``) or raise the ``GN910`` diagnostic naming its package."""
    top = module.split(".")[0]
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        # gnc's own module failing on a listed package (``from ppl import ...``): name that one
        inner = (exc.name or "").split(".")[0]
        if inner in PACKAGES:
            raise missing(inner, feature, exc) from None
        if top == "gnc":
            raise  # a bug in gnc, not a missing piece
        raise missing(top, feature, exc) from None
    except OSError as exc:  # a broken shared library can surface as OSError on some platforms
        raise missing(top, feature, exc) from None


def import_error_diagnostic(exc: ImportError) -> GncError | None:
    """``GN910`` for an :class:`ImportError` of a listed third-party package, else ``None`` (a bug)."""
    name = exc.name or ""
    top = name.split(".")[0]
    if top in PACKAGES:
        return missing(top, PACKAGES[top].purpose[:1].upper() + PACKAGES[top].purpose[1:], exc)
    # a broken extension module: "libppl.so.14: cannot open shared object file" (name unset)
    tb = exc.__traceback__
    while tb is not None:
        mod = tb.tb_frame.f_globals.get("__name__", "")
        if mod.split(".")[0] in PACKAGES:
            top = mod.split(".")[0]
            return missing(top, PACKAGES[top].purpose[:1].upper() + PACKAGES[top].purpose[1:], exc)
        tb = tb.tb_next
    return None
