"""Reading a program: the main file and every module it ``use``s, parsed, in dependency order.

``use rover`` resolves to ``rover.gn`` in the using file's own folder first, then in the
standard library shipped with gnc (``stdlib/``); ``use a.b`` to ``a/b.gn``.  A module is read
once however often it is used; a cycle of uses is an error.  The file ``-`` is standard input
(named ``<stdin>`` in diagnostics; its ``use``s resolve from the working directory).
"""

from __future__ import annotations

import os
import stat
import sys
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING

from gnc.diagnostics import (Diagnostic, DiagnosticBag, GncError, Note, SourceMap, did_you_mean, display_path,
                             printable)

if TYPE_CHECKING:  # the .gn parser (lark, the AST classes) is imported when a .gn file is loaded, not
    from gnc.ir import ast  # by `gnc check model.hy`, which only asks what kind of file it has



@dataclass(frozen=True)
class LoadedProgram:
    main: ast.Module
    modules: tuple[ast.Module, ...]  # dependencies first, the main module last
    module_names: dict[str, str]  # module name as used -> file
    sources: SourceMap


def stdlib_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "stdlib"


#: The name diagnostics give the source read from standard input (the command-line file ``-``).
STDIN_NAME = "<stdin>"
_read_texts: dict[str, str] = {}  # STDIN_NAME -> the raw text of standard input, once read


def is_stdin(path: str | os.PathLike) -> bool:
    return os.fspath(path) == "-"


def source_name(path: str | os.PathLike) -> str:
    """The name of a source in diagnostics: ``<stdin>`` for ``-``, else the displayed path."""
    return STDIN_NAME if is_stdin(path) else display_path(path)


def read_raw(path: str | os.PathLike) -> str:
    """The exact text of a source: ``-`` is standard input (read once, then remembered); a file must
    be a regular file (a directory, device, FIFO or socket is refused at once, GN901) holding UTF-8
    (GN902).  Line endings and a byte-order mark are kept; :func:`read_source` removes them."""
    name = source_name(path)
    if is_stdin(path):
        if STDIN_NAME not in _read_texts:
            data = sys.stdin.buffer.read() if hasattr(sys.stdin, "buffer") else sys.stdin.read().encode("utf-8")
            _read_texts[STDIN_NAME] = _decode(data, name)
        return _read_texts[STDIN_NAME]
    try:
        info = os.stat(path)
    except OSError as exc:
        raise GncError(Diagnostic("GN901", f"cannot read '{printable(name)}': {exc.strerror or exc}")) from None
    if stat.S_ISDIR(info.st_mode):
        raise GncError(Diagnostic("GN901", f"cannot read '{printable(name)}': it is a directory"))
    if not stat.S_ISREG(info.st_mode):
        raise GncError(Diagnostic("GN901", f"cannot read '{printable(name)}': not a regular file "
                                  "(a device, FIFO or socket)", help="to read standard input, give '-' as the file"))
    try:
        with open(path, "rb") as handle:
            data = handle.read()
    except OSError as exc:
        raise GncError(Diagnostic("GN901", f"cannot read '{printable(name)}': {exc.strerror or exc}")) from None
    return _decode(data, name)


def _decode(data: bytes, name: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise GncError(Diagnostic("GN902", f"cannot read '{printable(name)}': not UTF-8 text ({exc.reason} "
                                  f"at byte {exc.start})")) from None


def normalise(text: str) -> str:
    """Source text as the readers see it: a leading UTF-8 byte-order mark dropped, CRLF read as LF.

    One rule for line breaks, shared by the lexer, diagnostics and ``gnc fmt``: a line ends at LF
    (``\\n``) or CRLF.  Nothing else breaks a line: a lone CR, form feed, vertical tab, NEL,
    U+2028 or U+2029 is an ordinary character (inside a comment it is part of the comment)."""
    if text.startswith("\ufeff"):
        text = text[1:]
    return text.replace("\r\n", "\n")


def read_source(path: str | Path, bag: DiagnosticBag | None = None) -> str:
    """The text of a source, normalised (:func:`normalise`); ``-`` is standard input."""
    return normalise(read_raw(path))


def looks_like_hytech(path: str | os.PathLike) -> bool:
    """For a source without a suffix (standard input): does its first word open a HyTech model
    (``var`` or ``automaton``, after ``--`` comments)?  A goal network starts with a declaration
    keyword (``use``, ``state``, ``goal``, ...), after ``#`` comments."""
    for line in read_source(path).split("\n"):
        words = line.split()
        if not words or line.lstrip().startswith(("--", "#")):
            continue
        return words[0].split(":")[0] in ("var", "automaton")
    return False


def forget_read_texts() -> None:
    _read_texts.clear()


def load_text(text: str, file: str) -> LoadedProgram:
    """Parse ``text`` as the main module (its ``use``s resolved relative to ``file``)."""
    from gnc.parser.goalnet import parse_text

    text = normalise(text)
    sources = SourceMap()
    sources.add(file, text)
    bag = DiagnosticBag()
    loaded: dict[Path, ast.Module] = {}
    order: list[ast.Module] = []
    names: dict[str, str] = {}
    try:
        main = parse_text(text, file)
    except GncError as exc:
        raise GncError(exc.diagnostics, sources) from None
    _load_uses(main, Path(file).resolve().parent, bag, sources, loaded, order, names, stack=[Path(file).resolve()])
    if bag.has_errors:
        raise GncError(bag.items, sources)
    return LoadedProgram(main, tuple(order) + (main,), names, sources)


def load_file(path: str | Path) -> LoadedProgram:
    """Load a program from a file, or from standard input when ``path`` is ``-``."""
    return load_text(read_source(path), source_name(path))


def _candidates(name: ast.Name, folder: Path) -> list[Path]:
    rel = Path(*name.parts).with_suffix(".gn")
    return [folder / rel, stdlib_dir() / rel]


def _is_file(path: Path) -> bool:
    """``path.is_file()``, false for a path the file system cannot even look up (a module name
    longer than a file name may be: ``ENAMETOOLONG``), which is a module not found."""
    try:
        return path.is_file()
    except OSError:
        return False


def _load_uses(module, folder, bag, sources, loaded, order, names, stack):
    from gnc.ir import ast
    from gnc.parser.goalnet import parse_text

    for decl in module.decls:
        if not isinstance(decl, ast.Use):
            continue
        found = next((p for p in _candidates(decl.module, folder) if _is_file(p)), None)
        if found is None:
            known = [p.stem for p in stdlib_dir().glob("*.gn")] + [p.stem for p in folder.glob("*.gn")]
            bag.error("GN101", f"module '{decl.module.dotted}' not found", decl.module.span,
                      label=did_you_mean(decl.module.dotted, known),
                      notes=(Note(f"looked in {display_path(folder)} and the standard library"),))
            continue
        found = found.resolve()
        if found in stack:
            chain = " -> ".join(p.stem for p in stack[stack.index(found):] + [found])
            bag.error("GN102", f"modules use each other in a cycle: {chain}", decl.span)
            continue
        names[decl.module.dotted] = display_path(found)
        if found in loaded:
            continue
        file = display_path(found)
        text = read_source(found)
        sources.add(file, text)
        try:
            sub = parse_text(text, file)
        except GncError as exc:
            bag.extend(exc.diagnostics)
            continue
        loaded[found] = sub
        _load_uses(sub, found.parent, bag, sources, loaded, order, names, stack + [found])
        order.append(sub)
