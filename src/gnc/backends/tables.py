"""``--target tables``: the elaboration and transition logic tables (the paper's Tables I-II), Markdown.

* **Elaboration logic**, one table per goal with tactics on controllable variables:
  ``Tactic | Starts in | Fail to | Fail conditions`` — where each tactic starts, where the
  network goes when it cannot be elaborated, and why it cannot.
* **Transition logic**, for the controllable variables' automaton: ``From`` a location, the
  conditions to go to each location, ``Success``, or ``Fail`` (``Safing``), with the
  uncontrollable events that cause failure.

Both are read off the lowered automata, so the tables and the verified model cannot drift.
"""

from __future__ import annotations

from gnc.backends.ir import cond as cond_text
from gnc.diagnostics import printable
from gnc.ir import goalnet as ir
from gnc.lowering.automata import GOALS, SAFING, SUCCESS, Lowered, lower
from gnc.analysis.report import StaticReport


def _cell(text: str) -> str:
    return text.replace("|", "\\|") or " "


def _levels(net: ir.GoalNetwork) -> dict[str, tuple[str, ...]]:
    return {n: v.domain.levels for n, v in net.states.items() if isinstance(v.domain, ir.LevelType)}


def _constraint_text(goal: ir.Goal, net: ir.GoalNetwork) -> str:
    c = goal.constraint
    if isinstance(c, ir.LevelSet):
        levels = _levels(net)[goal.var]
        return f"{goal.var} in {{{', '.join(l for l in levels if l in c.allowed)}}}"
    return type(c).__name__


def elaboration_tables(report: StaticReport, lowered: Lowered) -> list[str]:
    net, sched = report.network, report.schedule
    csv = {n for n, v in net.states.items() if v.category == "controllable"}
    out: list[str] = []
    for goal in net.goals.values():
        if len(goal.tactics) < 2:
            continue
        bodies = [ir.elaboration_goals(t.body) for t in goal.tactics]
        if not any(net.goals[g].var in csv for body in bodies for g in net.subtree(body)):
            continue
        out.append(f"### Elaboration logic: {goal.name}\n")
        out.append("| Tactic | Starts in | Fail to | Fail conditions |")
        out.append("|---|---|---|---|")
        rank = sched.start(goal.name)
        for k, (tactic, body) in enumerate(zip(goal.tactics, bodies)):
            starts = [name for name, config in lowered.locations.items()
                      if set(body) & config.running and sched.groups[config.group].start == rank]
            fail_to = f"tactic {k + 2}" if k + 1 < len(goal.tactics) else SAFING
            reasons = []
            if tactic.guard is not None:
                reasons.append(f"not {cond_text(tactic.guard, _levels(net))}")
            for name in net.subtree(body):
                g = net.goals[name]
                if not isinstance(g.constraint, ir.LevelSet):
                    continue
                if g.origin == "before":
                    reasons.append(f"{_constraint_text(g, net)} fails before {g.owner} starts")
                elif sched.start(name) == rank:
                    owner = g.owner or g.name
                    reasons.append(f"{_constraint_text(g, net)} does not hold when {owner} starts")
            label = f"{tactic.index} ({' then '.join(body)})"
            out.append(f"| {_cell(label)} | {_cell(', '.join(starts) or '(unreachable)')} | {fail_to} | "
                       f"{_cell('; '.join(dict.fromkeys(reasons)) or '—')} |")
        out.append("")
    return out


def transition_table(report: StaticReport, lowered: Lowered) -> list[str]:
    goals = lowered.system.automaton(GOALS)
    csv = [n for n, v in report.network.states.items() if v.category == "controllable"]
    targets = [n for n in goals.location_names if n not in (SUCCESS, SAFING)] + [SUCCESS, SAFING]
    out = [f"### Transition logic: {', '.join(csv)} (automaton `{GOALS}`)\n"]
    out.append("| From | " + " | ".join("Fail" if t == SAFING else t for t in targets) + " |")
    out.append("|---|" + "---|" * len(targets))
    for loc in goals.locations:
        if loc.name in (SUCCESS, SAFING):
            continue
        cells = {t: [] for t in targets}
        for t in loc.transitions:
            if t.target == loc.name and t.label is not None:
                continue  # an uncontrollable event that changes nothing here
            guard = " & ".join(str(c) for c in t.guard) or "true"
            text = f"on {t.label}" + (f" if {guard}" if t.guard else "") if t.label else guard
            cells[t.target].append(text)
        row = [loc.name] + ["; ".join(cells[t]) for t in targets]
        out.append("| " + " | ".join(_cell(c) for c in row) + " |")
    out.append("")
    return out


def convert(report: StaticReport) -> str:
    lowered = lower(report)
    parts = [f"# Logic tables of {printable(report.network.file)}", "",
             "Read off the hybrid automata that `gnc check` verifies (`gnc compile --target hytech`).", ""]
    parts += elaboration_tables(report, lowered)
    parts += transition_table(report, lowered)
    levels = [d for d in lowered.degrading.values()]
    if levels:
        parts.append("Levels read by the guards: " + "; ".join(
            f"`{d.level_var}` = " + ", ".join(f"{d.rank(l)} for {l}" for l in d.levels) for d in levels) + ".")
        parts.append("")
    return "\n".join(parts)


__all__ = ["convert", "elaboration_tables", "transition_table"]
