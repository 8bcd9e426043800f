"""Backends: one module per target, each a pure ``convert(program) -> str``.

Targets that print automata (``hytech``, ``phaver``, ``dot``) also take a HyTech model
(``gnc compile model.hy``): their module has ``convert_system(system, file) -> str``.

The table below is the only place that names them; modules are imported when their target
is asked for, so ``gnc compile --target ir`` never imports cvxpy.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Target:
    summary: str
    module: str | None  # None: not implemented yet
    automata: bool = False  # also compiles a HyTech model (its module has convert_system)


TARGETS: dict[str, Target] = {
    "ir": Target("the canonical goal-network IR after the static checks", "gnc.backends.ir"),
    "hytech": Target("HyTech linear hybrid automata", "gnc.backends.hytech", automata=True),
    "phaver": Target("PHAVer linear hybrid automata (PHAVer, PHAVerLite)", "gnc.backends.phaver", automata=True),
    "python": Target("a standalone Python module that runs the mission", "gnc.backends.python"),
    "tables": Target("elaboration and transition logic tables (Markdown)", "gnc.backends.tables"),
    "dot": Target("Graphviz views of the goal network and the automata", "gnc.backends.dot", automata=True),
}


def render_template(name: str, data: dict, **filters) -> str:
    """Render ``templates/NAME`` (jinja2, strict undefined) with a prepared view ``data``."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("gnc.backends", "templates"),
                             undefined=jinja2.StrictUndefined, autoescape=False, keep_trailing_newline=True)
    env.filters.update(filters)
    return env.get_template(name).render(**data)
