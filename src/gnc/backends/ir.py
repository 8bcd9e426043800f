"""``--target ir``: the canonical printed form of the goal-network IR after the static checks.

An s-expression per declaration, exact rationals, implicit goals spelled out, then the
prepared network (time points in order, groups).  It is stable text meant for golden tests
and for reading what gnc understood.
"""

from __future__ import annotations

from fractions import Fraction

from gnc.analysis.report import StaticReport
from gnc.diagnostics import printable
from gnc.ir import goalnet as ir
from gnc.ir.linear import format_number, gn_spelling


def q(x: Fraction | None) -> str:
    return "inf" if x is None else format_number(x)


def point(p) -> str:
    return "(" + " ".join(q(x) for x in p) + ")"


def lin(e: ir.LinExpr) -> str:
    terms = [f"(* {q(c)} {v})" if c != 1 else v for v, c in e.coeffs]
    if e.const or not terms:
        terms.append(q(e.const))
    return terms[0] if len(terms) == 1 else "(+ " + " ".join(terms) + ")"


def cond(c: ir.Condition, levels: dict[str, tuple[str, ...]]) -> str:
    match c:
        case ir.LevelIn(var=var, allowed=allowed):
            order = levels.get(var, tuple(sorted(allowed)))
            return f"(in {var} {{{' '.join(l for l in order if l in allowed)}}})"
        case ir.Linear(constraint=k):
            return f"({gn_spelling(k.op)} {lin(k.expr)} 0)"
        case ir.AllOf(items=items):
            return "(and " + " ".join(cond(i, levels) for i in items) + ")"
        case ir.AnyOf(items=items):
            return "(or " + " ".join(cond(i, levels) for i in items) + ")"
        case ir.Negation(item=item):
            return f"(not {cond(item, levels)})"
        case ir.GoalActive(goal=goal):
            return f"(active {goal})"
        case ir.Safing():
            return "safing"
        case ir.Always():
            return "true"
    raise TypeError(f"not a condition: {c!r}")


def elab(e: ir.Elaboration) -> str:
    match e:
        case ir.Ref(goal=goal):
            return goal
        case ir.Seq(items=items):
            return "(seq " + " ".join(elab(i) for i in items) + ")"
        case ir.Par(items=items):
            return "(par " + " ".join(elab(i) for i in items) + ")"
    raise TypeError(f"not an elaboration: {e!r}")


def domain(d: ir.Domain) -> str:
    match d:
        case ir.LevelType(name=name, levels=levels):
            return f"(levels {name} {' '.join(levels)})"
        case ir.VectorDomain(components=components):
            return "(vector " + " ".join(components) + ")"
        case ir.RealDomain():
            return "real"
    raise TypeError(f"not a domain: {d!r}")


def constraint(c: ir.GoalConstraint, levels: tuple[str, ...] = ()) -> str:
    match c:
        case ir.AtPoint(point=p, site=site, corridor=corridor, tolerance=tol):
            parts = [f"(at {point(p)}"]
            if site:
                parts.append(f"(site {site})")
            if corridor is not None:
                parts.append(f"(corridor {q(corridor)})")
            parts.append(f"(tolerance {q(tol)}))")
            return " ".join(parts)
        case ir.OnRoute():
            return "(on-route)"
        case ir.LevelSet(allowed=allowed):
            return "(levels {" + " ".join(l for l in levels if l in allowed) + "})"
        case ir.Region(constraints=cons):
            return "(region " + " ".join(f"({gn_spelling(k.op)} {lin(k.expr)} 0)" for k in cons) + ")"
        case ir.Unconstrained():
            return "(unconstrained)"
    raise TypeError(f"not a constraint: {c!r}")


def convert(report: StaticReport) -> str:
    net = report.network
    levels = {n: v.domain.levels for n, v in net.states.items() if isinstance(v.domain, ir.LevelType)}
    out = [f"(goal-network {printable(net.file)}"]
    for name, t in net.types.items():
        out.append(f"  (type {name} {domain(t)})")
    for name, value in net.constants.items():
        out.append(f"  (const {name} {q(value)})")
    for site in net.sites.values():
        out.append(f"  (site {site.name} {point(site.point)})")
    for sensor in net.sensors.values():
        opts = "".join(f" ({k} {v if isinstance(v, str) else q(v)})" for k, v in sensor.options)
        out.append(f"  (sensor {sensor.name} {sensor.kind}{opts})")
    for inj in net.injections:
        out.append(f"  (inject {inj.name}" + (f" {q(inj.severity)}" if inj.severity is not None else "")
                   + f" (at {q(inj.t)}))")
    for var in net.states.values():
        parts = [f"  (state {var.name} {var.category} {domain(var.domain)}"]
        if var.speed:
            parts.append(f"(speed {q(var.speed[0])} {q(var.speed[1])})")
        if var.rate:
            parts.append(f"(rate {q(var.rate[0])} {q(var.rate[1])})")
        for label, b in (("controlled-by", var.controller), ("estimated-by", var.estimator)):
            if b is not None:
                parts.append(f"({label} {b.func}" + "".join(f" {a}" for a in b.args)
                             + "".join(f" ({k} {v if isinstance(v, str) else q(v)})" for k, v in b.options) + ")")
        if var.initial is not None:
            parts.append(f"(initially {var.initial if isinstance(var.initial, str) else point(var.initial)})")
        line = " ".join(parts)
        if isinstance(var.rule, tuple):
            cases = []
            for case in var.rule:
                cases.append(f"({case.level} {cond(case.when, levels) if case.when is not None else 'otherwise'})")
            line += "\n    (rule " + "\n          ".join(cases) + ")"
        elif var.rule is not None:
            line += f" (= {lin(var.rule)})"
        out.append(line + ")")
    for goal in net.goals.values():
        var_levels = levels.get(goal.var, ())
        head = f"  (goal {goal.name} {goal.kind} {goal.var} {constraint(goal.constraint, var_levels)}"
        extra = []
        if goal.is_implicit:
            extra.append(f"(implicit {goal.origin} {goal.owner})")
        for t in goal.tactics:
            guard = f" (when {cond(t.guard, levels)})" if t.guard is not None else ""
            extra.append(f"(tactic {t.index} {elab(t.body)}{guard})")
        if goal.during:
            extra.append("(during " + " ".join(goal.during) + ")")
        if goal.before:
            extra.append("(before " + " ".join(goal.before) + ")")
        if goal.duration is not None:
            extra.append(f"(duration {q(goal.duration[0])} {q(goal.duration[1])})")
        if goal.on_fail != "safe":
            extra.append(f"(on-fail {goal.on_fail})")
        out.append(head + "".join("\n    " + e for e in extra) + ")")
    out.append("  (roots " + " ".join(net.roots) + ")")
    for t in net.timings:
        out.append(f"  (timing {t.source} {t.target} {q(t.lo)} {q(t.hi)})")
    v = net.verify
    if v.params or v.degradations or v.unsafe:
        out.append("  (verify")
        for p in v.params:
            out.append(f"    (param {p.name}" + (f" {q(p.lo)} {q(p.hi)}" if p.lo is not None else "") + ")")
        for d in v.degradations:
            if isinstance(d, ir.AnytimeDegradation):
                out.append(f"    (degrades {d.var} anytime)")
            else:
                steps = " ".join(f"({s.source} {s.target} ({s.op} {d.clock} {lin(s.threshold)}))" for s in d.steps)
                out.append(f"    (degrades {d.var} (clock {d.clock} (rate {q(d.rate[0])} {q(d.rate[1])}) "
                           f"(initially {q(d.initial)})) {steps})")
        for u in v.unsafe:
            out.append(f"    (unsafe {u.name} {cond(u.when, levels)})")
        out.append("  )")
    sched = report.schedule
    out.append("  (time-points")
    for i, cls in enumerate(sched.classes):
        out.append(f"    (t{i} " + " ".join(str(p) for p in cls) + ")")
    out.append("  )")
    out.append("  (groups")
    for g in sched.groups:
        out.append(f"    (group {g.index} t{g.start} t{g.end} " + " ".join(g.goals) + ")")
    out.append("  ))")
    return "\n".join(out) + "\n"
