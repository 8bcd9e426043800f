"""The canonical layout of ``.gn`` source (``gnc fmt``): surface AST -> text.

Printing is meaning-preserving (``parse(format(m)) == m``; spans are ignored by equality)
and idempotent.  Layout: one declaration per paragraph, goal and state clauses indented
four spaces on their own lines, one-line declarations of the same kind kept together,
minimal parentheses.  Comments are kept: each comment is printed before the declaration
it precedes or sits in (a trailing comment moves to its own line above the declaration).
"""

from __future__ import annotations

from gnc.ir import ast
from gnc.ir.linear import format_number

INDENT = "    "
_EXPR_PREC = {"+": 1, "-": 1, "*": 2, "/": 2}
_ONE_LINE = (ast.Use, ast.TypeDecl, ast.ConstDecl, ast.SiteDecl, ast.SensorDecl, ast.TimingDecl, ast.InjectDecl)


def format_module(module: ast.Module) -> str:
    comments = sorted(module.comments, key=lambda c: c.line)
    out: list[str] = []
    previous: ast.Decl | None = None
    ci = 0
    for decl in module.decls:
        first_line = decl.span.line if decl.span else 0
        last_line = decl.span.end_line if decl.span else 0
        leading = []
        while ci < len(comments) and comments[ci].line <= last_line:
            leading.append(comments[ci].text)
            ci += 1
        text = format_decl(decl)
        if previous is not None:
            together = (type(decl) is type(previous) and isinstance(decl, _ONE_LINE) and not leading
                        and "\n" not in text)
            out.append("" if together else "\n")
        gap = [""] if leading and comments[ci - 1].line < first_line - 1 else []
        block = "\n".join(leading + gap + [text])
        out.append(block + "\n")
        previous = decl
    trailing = [c.text for c in comments[ci:]]
    if trailing:
        out.append(("\n" if out else "") + "\n".join(trailing) + "\n")
    return "".join(out)


def format_decl(decl: ast.Decl) -> str:
    match decl:
        case ast.Use(module=module):
            return f"use {module.dotted}"
        case ast.TypeDecl(name=name, body=body):
            return f"type {name} = {format_type(body)}"
        case ast.ConstDecl(name=name, value=value):
            return f"const {name} = {format_expr(value)}"
        case ast.SiteDecl(name=name, value=value):
            return f"site {name} = {format_expr(value)}"
        case ast.SensorDecl(name=name, kind=kind, args=args):
            suffix = "(" + ", ".join(f"{a.name} = {format_expr(a.value)}" for a in args) + ")" if args else ""
            return f"sensor {name} : {kind}{suffix}"
        case ast.StateDecl():
            return _format_state(decl)
        case ast.GoalDecl():
            return _format_goal(decl)
        case ast.TimingDecl(source=s, target=t, interval=i):
            return f"timing {s.kind}({s.goal}) -> {t.kind}({t.goal}) in {format_interval(i)}"
        case ast.VerifyDecl(items=items):
            return "\n".join(["verify"] + [INDENT + format_verify_item(i) for i in items])
        case ast.InjectDecl(call=call, at=at):
            return f"inject {_format_call(call)} at {format_expr(at)}"
    raise TypeError(f"not a declaration: {decl!r}")


def format_type(t: ast.TypeRef) -> str:
    match t:
        case ast.LevelsType(levels=levels):
            return "levels " + " < ".join(levels)
        case ast.VectorType(components=components):
            return "vector(" + ", ".join(components) + ")"
        case ast.RealType():
            return "real"
        case ast.NamedType(name=name):
            return name.dotted
    raise TypeError(f"not a type: {t!r}")


def _format_state(d: ast.StateDecl) -> str:
    head = f"state {', '.join(d.names)} : {d.category} {format_type(d.type)}"
    lines = [head]
    clauses = [_format_state_clause(c) for c in d.clauses]
    if len(clauses) <= 1 and d.rule is None and len(head) + sum(len(c) + 1 for c in clauses) <= 100:
        return " ".join([head] + clauses)
    lines += [INDENT + c for c in clauses]
    if isinstance(d.rule, ast.RuleTable):
        lines[-1] += " ="
        for case in d.rule.cases:
            if case.cond is None:
                lines.append(f"{INDENT}{case.level} otherwise")
            else:
                lines.append(f"{INDENT}{case.level} if {format_cond(case.cond)}")
    elif d.rule is not None:
        lines[-1] += " = " + format_expr(d.rule)
    return "\n".join(lines)


def _format_state_clause(c: ast.StateClause) -> str:
    match c.kind:
        case "speed" | "rate":
            return f"{c.kind} in {format_interval(c.value)}"
        case "estimated" | "controlled":
            return f"{c.kind} by {_format_call(c.value)}"
        case "initially":
            return f"initially {format_expr(c.value)}"
    raise TypeError(f"not a state clause: {c!r}")


def _format_call(call: ast.Call) -> str:
    if not call.args:
        return call.func.dotted
    args = (f"{a.name} = {format_expr(a.value)}" if isinstance(a, ast.Arg) else format_expr(a) for a in call.args)
    return f"{call.func.dotted}({', '.join(args)})"


def _format_goal(d: ast.GoalDecl) -> str:
    head = f"goal {d.name} : {d.kind} {d.state}"
    if d.constraint is not None:
        head += " " + format_constraint(d.constraint)
    return "\n".join([head] + [INDENT + format_goal_clause(c) for c in d.clauses])


def format_constraint(c: ast.Constraint) -> str:
    match c:
        case ast.AtConstraint(target=target, within=within, tolerance=tolerance):
            text = f"at {format_expr(target)}"
            if within is not None:
                text += f" within {format_expr(within)}"
            if tolerance is not None:
                text += f" tolerance {format_expr(tolerance)}"
            return text
        case ast.OnRoute():
            return "on route"
        case ast.InLevels(levels=levels):
            return "in {" + ", ".join(levels) + "}"
        case ast.LevelCmp(op=op, level=level):
            return f"{op} {level}"
        case ast.Where(cond=cond):
            return f"where {format_cond(cond)}"
    raise TypeError(f"not a constraint: {c!r}")


def format_goal_clause(c: ast.GoalClause) -> str:
    match c:
        case ast.Elaborates(body=body):
            return f"elaborates {format_elab(body)}"
        case ast.TacticClause(body=body, guard=guard):
            return f"tactic {format_elab(body)}" + (f" when {format_cond(guard)}" if guard is not None else "")
        case ast.During(cond=cond):
            return f"during {format_cond(cond)}"
        case ast.Before(cond=cond):
            return f"before {format_cond(cond)}"
        case ast.Duration(interval=interval):
            return f"duration {format_interval(interval)}"
        case ast.OnFail(action=action):
            return f"on fail {action}"
    raise TypeError(f"not a goal clause: {c!r}")


def format_elab(e: ast.Elab, parent: int = 0) -> str:
    match e:
        case ast.ERef(name=name):
            return name
        case ast.ESeq(items=items):
            text = " then ".join(format_elab(i, 1) for i in items)
            return f"({text})" if parent >= 1 else text
        case ast.EPar(items=items):
            text = " with ".join(format_elab(i, 2) for i in items)
            return f"({text})" if parent >= 2 else text
    raise TypeError(f"not an elaboration: {e!r}")


def format_verify_item(item: ast.VerifyItem) -> str:
    match item:
        case ast.ParamItem(names=names, range=rng):
            return "param " + ", ".join(names) + (f" in {format_interval(rng)}" if rng is not None else "")
        case ast.DegradeItem(state=state, parts=None):
            return f"{state} degrades anytime"
        case ast.DegradeItem(state=state, parts=parts):
            text = f"{state} degrades " + ", ".join(_format_degrade_part(p) for p in parts)
            if len(text) <= 96:
                return text
            return f"{state} degrades " + f",\n{INDENT * 2}".join(_format_degrade_part(p) for p in parts)
        case ast.UnsafeItem(name=name, cond=cond):
            return "unsafe " + (f"{name} " if name else "") + f": {format_cond(cond)}"
    raise TypeError(f"not a verify item: {item!r}")


def _format_degrade_part(p: ast.DegradePart) -> str:
    match p:
        case ast.DegradeStep(source=s, target=t, var=v, op=op, threshold=th):
            return f"{s} -> {t} at {v} {op} {format_expr(th)}"
        case ast.DegradeRate(name=name, interval=interval):
            return f"{name} in {format_interval(interval)}"
        case ast.DegradeInit(var=var, value=value):
            return f"{var} = {format_expr(value)} initially"
    raise TypeError(f"not a degradation part: {p!r}")


def format_interval(i: ast.Interval) -> str:
    return f"[{format_expr(i.lo)}, {format_expr(i.hi)}]"


def format_cond(c: ast.Cond, parent: int = 0) -> str:
    match c:
        case ast.BoolOp(op=op, items=items):
            prec = 1 if op == "or" else 2
            text = f" {op} ".join(format_cond(i, prec) for i in items)
            return f"({text})" if parent >= prec else text
        case ast.Not(item=item):
            return f"not {format_cond(item, 3)}"
        case ast.Compare(left=left, op=op, right=right):
            return f"{format_expr(left)} {op} {format_expr(right)}"
        case ast.Member(expr=expr, levels=levels):
            return f"{format_expr(expr)} in {{{', '.join(levels)}}}"
        case ast.Active(goal=goal):
            return f"active({goal})"
        case ast.TrueCond():
            return "true"
        case ast.SafingCond():
            return "safing"
    raise TypeError(f"not a condition: {c!r}")


def format_expr(e: ast.Expr, parent: int = 0, right: bool = False) -> str:
    match e:
        case ast.Num(value=value, text=text):
            return text or format_number(value)
        case ast.Name():
            return e.dotted
        case ast.Inf():
            return "inf"
        case ast.Point(items=items):
            return "(" + ", ".join(format_expr(i) for i in items) + ")"
        case ast.Neg(operand=operand):
            text = "-" + format_expr(operand, 3)
            return f"({text})" if parent >= 3 else text
        case ast.BinOp(op="/", left=ast.Num(text=a), right=ast.Num(text=b)) if a.isdigit() and b.isdigit():
            return f"{a}/{b}"  # a rational literal
        case ast.BinOp(op=op, left=left, right=rhs):
            prec = _EXPR_PREC[op]
            text = f"{format_expr(left, prec)} {op} {format_expr(rhs, prec, right=True)}"
            # Left-associative: a right operand of equal precedence needs parentheses.
            if parent > prec or (parent == prec and right):
                return f"({text})"
            return text
    raise TypeError(f"not an expression: {e!r}")
