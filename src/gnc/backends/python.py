"""``--target python``: a standalone Python module that flies the mission (``python mission.py``).

:func:`view` gathers what the module embeds — the main file and every used module outside the
standard library, each in canonical layout — and the jinja2 template wraps them in a ``main``
that runs gnc's goal executive with ``gnc run``'s flags.
"""

from __future__ import annotations

from pathlib import Path

from gnc.backends import render_template
from gnc.lowering.restrictions import StaticReport
from gnc.parser.goalnet import parse_text
from gnc.parser.loader import read_source, stdlib_dir
from gnc.parser.printer import format_module


def view(report: StaticReport) -> dict:
    net = report.network
    main = Path(net.file)
    sources = [(main.name, format_module(parse_text(read_source(main), net.file)))]
    stdlib = stdlib_dir().resolve()
    for file in net.modules[1:]:
        path = Path(file).resolve()
        if stdlib in path.parents:
            continue
        rel = path.relative_to(main.resolve().parent) if main.resolve().parent in path.parents else Path(path.name)
        sources.append((rel.as_posix(), format_module(parse_text(read_source(path), file))))
    return {
        "title": f"Mission {main.stem}: the goal network of {main.name}, flown by gnc's goal executive.",
        "source": net.file,
        "module_name": main.stem,
        "main_name": main.name,
        "sources": sources,
    }


def render(data: dict) -> str:
    return render_template("mission.py.j2", data, pyrepr=repr)  # Python literals for the sources


def convert(report: StaticReport) -> str:
    return render(view(report))
