"""Cached LALR tables for gnc's two grammars (``goalnet.lark``, ``hytech.lark``).

Building lark's LALR(1) tables costs a few tenths of a second per grammar, on every start.
:func:`lalr` builds a parser once and keeps its tables in the user's cache directory
(``$GNC_CACHE_DIR``, else ``$XDG_CACHE_HOME/gnc``, else ``~/.cache/gnc``; created private, mode
0700).  A cache file is named after the SHA-256 of the grammar text, the parser options, lark's
version and Python's, and lark checks the same digest in the file before using it, so an edited
grammar, another lark or another interpreter never reads stale tables.  When the directory cannot
be created or written (read-only home, sandbox) the tables are built in memory, silently: the
cache only saves time, it never changes a parse.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path


def cache_dir() -> Path | None:
    """The private directory for cached tables, or ``None`` when it cannot be used."""
    base = os.environ.get("GNC_CACHE_DIR")
    if base:
        path = Path(base)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        path = (Path(xdg) if xdg else Path.home() / ".cache") / "gnc"
    try:
        path.mkdir(mode=0o700, parents=True, exist_ok=True)
    except OSError:
        return None
    if not path.is_dir() or not os.access(path, os.W_OK | os.X_OK):
        return None
    return path


def cache_file(name: str, grammar: str, options: dict) -> Path | None:
    """Where the tables of ``grammar`` with ``options`` are cached (``None``: no usable cache)."""
    import lark

    directory = cache_dir()
    if directory is None:
        return None
    key = grammar + repr(sorted(options.items())) + lark.__version__ + repr(sys.version_info[:2])
    digest = hashlib.sha256(key.encode("utf-8")).hexdigest()[:24]
    return directory / f"{name}-{digest}.lalr"


def lalr(name: str, grammar: str, **options):
    """A ``lark.Lark`` LALR parser for ``grammar``, its tables from the cache when present."""
    from lark import Lark

    options = dict(options, parser="lalr")
    path = cache_file(name, grammar, options)
    if path is not None:
        try:
            # cache_grammar: a parser from the cache keeps ``.grammar`` (the fuzzers derive from it)
            return Lark(grammar, cache=str(path), cache_grammar=True, **options)
        except OSError:
            pass
    return Lark(grammar, **options)
