"""``--target dot``: Graphviz views of the goal network (Fig. 3) and its automata (Figs. 6-7).

:func:`view` prepares plain data (tested on its own); the jinja2 template only lays it out.
Self-loops of uncontrollable events that change nothing are left out of the picture to keep
it readable (they are in the automata: see ``--target hytech``).
"""

from __future__ import annotations

from gnc.backends import render_template
from gnc.backends.ir import constraint as constraint_text
from gnc.diagnostics import printable
from gnc.ir import automaton as ha
from gnc.ir import goalnet as ir
from gnc.analysis.report import StaticReport


def _esc(text: str) -> str:
    """Text for a DOT double-quoted string: backslashes and quotes escaped, control characters
    (newlines included) written as escapes, so no input text can close the string or the graph."""
    return printable(text.replace("\\", "\\\\").replace('"', '\\"'))


def view(report: StaticReport | None, system: ha.System | None, file: str | None = None) -> dict:
    """The picture's data: the goal network's goals and elaborations (none for a HyTech model,
    ``report`` None) and the automata of ``system``."""
    net = report.network if report is not None else None
    goals, edges = [], []
    for goal in (net.goals.values() if net is not None else ()):
        var = net.states[goal.var]
        levels = var.domain.levels if isinstance(var.domain, ir.LevelType) else ()
        label = f"{_esc(goal.name)}\\n{goal.kind} {_esc(goal.var)} {_esc(constraint_text(goal.constraint, levels))}"
        if goal.duration is not None:
            lb, ub = goal.duration
            label += f"\\nduration [{lb}, {'inf' if ub is None else ub}]"
        goals.append({
            "id": goal.name,
            "shape": "box" if not goal.is_implicit else "note",
            "style": "rounded" if var.category == "controllable" else "rounded,dashed",
            "label": label,
        })
        for tactic in goal.tactics:
            for child in ir.elaboration_goals(tactic.body):
                label = f"tactic {tactic.index}" if len(goal.tactics) > 1 else ""
                edges.append({"parent": goal.name, "child": child, "style": "dashed", "label": label})
        for child in goal.during:
            edges.append({"parent": goal.name, "child": child, "style": "dotted", "label": "during"})
        for child in goal.before:
            edges.append({"parent": goal.name, "child": child, "style": "dotted", "label": "before"})
    automata = []
    for a in (system.automata if system is not None else ()):
        locs, transitions = [], []
        for loc in a.locations:
            body = [_esc(str(c)) for c in loc.invariant]
            rates = [_esc(ha.format_constraint(c, "d")) for c in loc.rates]
            label = _esc(loc.name) + ("\\n" + " & ".join(body) if body else "") + ("\\n" + ", ".join(rates) if rates else "")
            shape = "doublecircle" if loc.name == a.initial_location else "ellipse"
            locs.append({"name": loc.name, "shape": shape, "label": label})
            for t in loc.transitions:
                if t.target == loc.name and not t.guard and not t.resets:
                    continue
                guard = " & ".join(_esc(str(c)) for c in t.guard)
                label = " ".join(x for x in (guard, f"sync {_esc(t.label)}" if t.label else "") if x)
                transitions.append({"source": loc.name, "target": t.target, "label": label,
                                    "dashed": t.label is not None})
        automata.append({"name": a.name, "locations": locs, "transitions": transitions})
    name = net.file if net is not None else (file or "<input>")
    return {"source": name, "name": name, "goals": goals, "elaborations": edges, "automata": automata}


def render(data: dict) -> str:
    # ids and names go through ``dq`` (quoted-string escapes), comments through ``comment``;
    # labels are escaped piece by piece in view() (they hold DOT's own \\n line breaks).
    return render_template("network.dot.j2", data, dq=_esc, comment=printable)


def convert(report: StaticReport) -> str:
    from gnc.lowering.automata import lower

    return render(view(report, lower(report).system))


def convert_system(system: ha.System, file: str) -> str:
    """The automata of a HyTech model (``gnc compile model.hy --target dot``)."""
    return render(view(None, system, file))
