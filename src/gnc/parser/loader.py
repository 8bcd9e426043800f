"""Reading a program: the main file and every module it ``use``s, parsed, in dependency order.

``use rover`` resolves to ``rover.gn`` in the using file's own folder first, then in the
standard library shipped with gnc (``stdlib/``); ``use a.b`` to ``a/b.gn``.  A module is read
once however often it is used; a cycle of uses is an error.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from gnc.diagnostics import Diagnostic, DiagnosticBag, GncError, Note, SourceMap, display_path, did_you_mean
from gnc.ir import ast
from gnc.parser.goalnet import parse_text


@dataclass(frozen=True)
class LoadedProgram:
    main: ast.Module
    modules: tuple[ast.Module, ...]  # dependencies first, the main module last
    module_names: dict[str, str]  # module name as used -> file
    sources: SourceMap


def stdlib_dir() -> Path:
    return Path(str(resources.files("gnc").joinpath("stdlib")))


def read_source(path: str | Path, bag: DiagnosticBag | None = None) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise GncError(Diagnostic("GN902", f"cannot read '{display_path(path)}': not UTF-8 text ({exc.reason})"))
    except OSError as exc:
        raise GncError(Diagnostic("GN901", f"cannot read '{display_path(path)}': {exc.strerror or exc}"))


def load_text(text: str, file: str) -> LoadedProgram:
    """Parse ``text`` as the main module (its ``use``s resolved relative to ``file``)."""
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
    file = display_path(path)
    return load_text(read_source(path), file)


def _candidates(name: ast.Name, folder: Path) -> list[Path]:
    rel = Path(*name.parts).with_suffix(".gn")
    return [folder / rel, stdlib_dir() / rel]


def _load_uses(module, folder, bag, sources, loaded, order, names, stack):
    for decl in module.decls:
        if not isinstance(decl, ast.Use):
            continue
        found = next((p for p in _candidates(decl.module, folder) if p.is_file()), None)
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
