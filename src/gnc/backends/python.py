"""``--target python``: a standalone Python module that flies the mission (``python mission.py``).

:func:`view` gathers what the module embeds — the main file and every used module outside the
standard library, each in canonical layout, taken from the program the front end read (no file is
read again) — and the jinja2 template wraps them in a ``main`` that runs gnc's goal executive with
``gnc run``'s flags.
"""

from __future__ import annotations

from pathlib import Path

from gnc.analysis.report import StaticReport
from gnc.backends import render_template
from gnc.parser.loader import stdlib_dir
from gnc.parser.printer import format_module


def view(report: StaticReport) -> dict:
    net = report.network
    main = Path(net.file)
    modules = {module.file: module for module in report.program.modules}  # as read by the front end
    sources = [(main.name, format_module(modules[net.file]))]
    stdlib = stdlib_dir().resolve()
    for file in net.modules[1:]:
        path = Path(file).resolve()
        if stdlib in path.parents:
            continue
        rel = path.relative_to(main.resolve().parent) if main.resolve().parent in path.parents else Path(path.name)
        sources.append((rel.as_posix(), format_module(modules[file])))
    return {
        "title": f"Mission {main.stem}: the goal network of {main.name}, flown by gnc's goal executive.",
        "source": net.file,
        "module_name": main.stem,
        "main_name": main.name,
        "sources": sources,
    }


def docstring_text(text: str) -> str:
    """``text`` safe inside a triple-quoted docstring: backslashes and quotes escaped, control and
    other unprintable characters (newlines included) written as escapes.  No file name can end
    the docstring early and inject code."""
    out = []
    for c in text:
        if c == "\\":
            out.append("\\\\")
        elif c == '"':
            out.append('\\"')
        elif not c.isprintable():
            code = ord(c)
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}")
        else:
            out.append(c)
    return "".join(out)


def render(data: dict) -> str:
    # Every text from the input goes through a filter: Python literals (repr) for the embedded
    # sources and names, docstring escapes for the prose.  autoescape is off (not HTML).
    return render_template("mission.py.j2", data, pyrepr=repr, doc=docstring_text)


def convert(report: StaticReport) -> str:
    return render(view(report))
