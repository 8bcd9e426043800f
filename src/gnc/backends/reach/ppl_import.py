"""Importing pplpy without paying for ``importlib.metadata``.

gmpy2 (which pplpy imports) runs ``import importlib.metadata as imp; gmpy2.__version__ =
imp.version('gmpy2')`` when it initialises.  ``importlib.metadata`` pulls in ``email``,
``zipfile``, ``csv`` and more: about 25-35 ms, the largest single import of ``gnc check``, for one
version string.  :func:`import_ppl` reads that string from gmpy2's ``METADATA`` file beforehand
(the file ``importlib.metadata`` would read: the ``gmpy2-*.dist-info`` beside the package) and
lets gmpy2 find a stand-in module that answers ``version('gmpy2')`` with it; any other use of
the stand-in imports the real module and delegates to it.  The stand-in is gone from
``sys.modules`` once pplpy is imported.  When the version cannot be read unambiguously, or
``importlib.metadata`` is already imported, pplpy is imported the ordinary way.
"""

from __future__ import annotations

import sys
import types


def gmpy2_version() -> str | None:
    """The ``Version`` of the one ``gmpy2`` distribution beside the ``gmpy2`` package, or ``None``."""
    from importlib.util import find_spec
    from pathlib import Path

    try:
        spec = find_spec("gmpy2")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    site = Path(next(iter(spec.submodule_search_locations))).parent
    found = []
    for info in site.glob("gmpy2-*.dist-info"):
        try:
            head = (info / "METADATA").read_text(encoding="utf-8").split("\n\n", 1)[0]
        except OSError:
            return None
        fields = dict(line.split(": ", 1) for line in head.splitlines() if ": " in line)
        if fields.get("Name", "").lower() != "gmpy2" or "Version" not in fields:
            return None
        found.append(fields["Version"].strip())
    return found[0] if len(found) == 1 else None


class _StandIn(types.ModuleType):
    """``importlib.metadata`` for gmpy2's initialisation: its own version known, all else real."""

    def __init__(self, versions: dict[str, str]) -> None:
        super().__init__("importlib.metadata")
        self._versions = versions

    def version(self, name: str) -> str:
        if name in self._versions:
            return self._versions[name]
        return _real().version(name)

    def __getattr__(self, attr: str):
        return getattr(_real(), attr)


def _real():
    if isinstance(sys.modules.get("importlib.metadata"), _StandIn):
        del sys.modules["importlib.metadata"]
    import importlib.metadata

    return importlib.metadata


def import_ppl() -> None:
    """``import ppl``, with gmpy2's version answered by the stand-in when it can be."""
    if "gmpy2" in sys.modules or "importlib.metadata" in sys.modules:
        import ppl  # noqa: F401
        return
    version = gmpy2_version()
    if version is None:
        import ppl  # noqa: F401
        return
    sys.modules["importlib.metadata"] = _StandIn({"gmpy2": version})
    try:
        import ppl  # noqa: F401
    finally:
        if isinstance(sys.modules.get("importlib.metadata"), _StandIn):
            del sys.modules["importlib.metadata"]
