"""Name resolution and type checking: surface AST (all modules) -> :class:`GoalNetwork`.

Every error of the program is collected before stopping.  What is checked here:

* every name refers to a declaration (with a 'did you mean' hint), declared once;
* constants fold to exact rationals (``1/10`` is ``Fraction(1, 10)``); sites are points;
* state variables: a category and a domain; speed bounds only on vector controllable
  variables, a rule only (and always) on dependent ones, initial values of the right type;
* level comparisons only between a discrete variable and a level of *its* type;
* goals constrain declared state variables with constraints that fit the domain; every
  referenced goal exists, is elaborated by one parent, and elaborations have no cycle;
* ``during``/``before`` conditions become implicit goals, one per constrained variable;
* the verification block: parameters, degradation models of discrete uncontrollable or
  dependent variables (downward steps only), unsafe sets.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Callable

from gnc.analysis.digraph import DiGraph, find_cycle
from gnc.diagnostics import DiagnosticBag, GncError, Note, Span, did_you_mean
from gnc.ir import ast
from gnc.ir import goalnet as ir
from gnc.ir.linear import CONVERSE
from gnc.parser.literals import MAX_COMPUTED_BITS, too_large
from gnc.parser.loader import LoadedProgram

SENSOR_KINDS = ("dgps", "ladar", "odometry")
DEFAULT_TOLERANCE = Fraction(1, 10)  # metres: how close an achieve-at goal must come to its point


class _Skip(Exception):
    """An error was recorded; abandon the construct being resolved."""


@dataclass
class _Symbol:
    kind: str  # type | const | site | sensor | state | goal | param | module
    decl: object
    span: Span | None
    module: str


@dataclass
class _Scope:
    symbols: dict[str, _Symbol] = field(default_factory=dict)
    modules: dict[str, str] = field(default_factory=dict)


def resolve(program: LoadedProgram) -> ir.GoalNetwork:
    """Resolve a loaded program; raise :class:`GncError` with every error found."""
    resolver = _Resolver(program)
    network = resolver.run()
    if resolver.bag.has_errors:
        raise GncError(resolver.bag.items, program.sources)
    return network


class _Resolver:
    def __init__(self, program: LoadedProgram):
        self.program = program
        self.bag = DiagnosticBag()
        self.scope = _Scope(modules=dict(program.module_names))
        self.types: dict[str, ir.Domain] = {}
        self.constants: dict[str, Fraction] = {}
        self.sites: dict[str, ir.Site] = {}
        self.sensors: dict[str, ir.Sensor] = {}
        self.states: dict[str, ir.StateVar] = {}
        self.params: dict[str, ir.Parameter] = {}
        self.clocks: dict[str, str] = {}  # clock name -> the variable it degrades
        self.goals: dict[str, ir.Goal] = {}
        self.implicit: dict[str, ir.Goal] = {}
        self._evaluating: set[str] = set()  # constants and sites being evaluated (cycle detection)
        self._failed: set[str] = set()  # constants and sites whose error is reported

    # ------------------------------------------------------------------ driver
    def run(self) -> ir.GoalNetwork:
        decls = [(m.file, d) for m in self.program.modules for d in m.decls]
        self._collect(decls)
        for file, d in decls:
            if isinstance(d, ast.TypeDecl):
                self._guard(self._type_decl, d)
        for file, d in decls:
            if isinstance(d, ast.ConstDecl):
                self._guard(self._const_decl, d)
        for file, d in decls:
            if isinstance(d, ast.SiteDecl):
                self._guard(self._site_decl, d)
            elif isinstance(d, ast.SensorDecl):
                self._guard(self._sensor_decl, d)
        verify = [d for _, d in decls if isinstance(d, ast.VerifyDecl)]
        for v in verify:  # parameters first: goals and rules may mention them
            for item in v.items:
                if isinstance(item, ast.ParamItem):
                    self._guard(self._param_item, item)
        for file, d in decls:
            if isinstance(d, ast.StateDecl):
                self._guard(self._state_decl, d, file)
        for v in verify:  # clocks before rules/goals that may read them
            for item in v.items:
                if isinstance(item, ast.DegradeItem) and item.parts is not None:
                    self._declare_clock(item)
        for file, d in decls:
            if isinstance(d, ast.StateDecl) and d.category == "dependent":
                self._guard(self._dependent_rule, d)
        self._check_dependent_cycles()
        goal_decls = [d for _, d in decls if isinstance(d, ast.GoalDecl)]
        for d in goal_decls:
            self._guard(self._goal_decl, d)
        roots = self._check_tree(goal_decls)
        timings = []
        for _, d in decls:
            if isinstance(d, ast.TimingDecl):
                t = self._guard(self._timing_decl, d)
                if t is not None:
                    timings.append(t)
        degradations, unsafe = [], []
        for v in verify:
            for item in v.items:
                if isinstance(item, ast.DegradeItem):
                    deg = self._guard(self._degrade_item, item)
                    if deg is not None:
                        degradations.append(deg)
                elif isinstance(item, ast.UnsafeItem):
                    u = self._guard(self._unsafe_item, item, len(unsafe) + 1)
                    if u is not None:
                        unsafe.append(u)
        seen_deg: dict[str, ir.Degradation] = {}
        for deg in degradations:
            if deg.var in seen_deg:
                self.bag.error("GN183", f"'{deg.var}' has two degradation models", deg.span,
                               notes=(Note("the first is here", seen_deg[deg.var].span),))
            seen_deg[deg.var] = deg
        injections = []
        for _, d in decls:
            if isinstance(d, ast.InjectDecl):
                inj = self._guard(self._inject_decl, d)
                if inj is not None:
                    injections.append(inj)
        goals = dict(self.goals)
        goals.update(self.implicit)
        return ir.GoalNetwork(
            file=self.program.main.file,
            types=self.types,
            constants=self.constants,
            sites=self.sites,
            sensors=self.sensors,
            states=self.states,
            goals=goals,
            roots=tuple(roots),
            timings=tuple(timings),
            verify=ir.Verify(tuple(self.params.values()), tuple(degradations), tuple(unsafe),
                             span=verify[0].span if verify else None),
            modules=tuple(m.file for m in reversed(self.program.modules)),
            injections=tuple(injections),
        )

    def _guard(self, fn: Callable, *args):
        try:
            return fn(*args)
        except _Skip:
            if not self.bag.has_errors:  # a construct must never vanish without a diagnostic
                raise RuntimeError(f"{fn.__name__} was abandoned without reporting an error") from None
            return None

    def _fail(self, code: str, message: str, span: Span | None, **kwargs):
        self.bag.error(code, message, span, **kwargs)
        raise _Skip

    # ------------------------------------------------------------------ symbols
    def _collect(self, decls) -> None:
        def declare(name: str, kind: str, decl, span, module):
            if name in self.scope.symbols:
                first = self.scope.symbols[name]
                self.bag.error("GN110", f"'{name}' is defined twice", span,
                               notes=(Note(f"first defined here (a {first.kind})", first.span),))
                return
            self.scope.symbols[name] = _Symbol(kind, decl, span, module)

        for file, d in decls:
            match d:
                case ast.TypeDecl():
                    declare(d.name, "type", d, d.name_span, file)
                case ast.ConstDecl():
                    declare(d.name, "const", d, d.name_span, file)
                case ast.SiteDecl():
                    declare(d.name, "site", d, d.name_span, file)
                case ast.SensorDecl():
                    declare(d.name, "sensor", d, d.name_span, file)
                case ast.StateDecl():
                    for name, span in zip(d.names, d.name_spans or [d.span] * len(d.names)):
                        declare(name, "state", d, span, file)
                case ast.GoalDecl():
                    declare(d.name, "goal", d, d.name_span, file)
                case ast.VerifyDecl():
                    for item in d.items:
                        if isinstance(item, ast.ParamItem):
                            for name in item.names:
                                declare(name, "param", item, item.span, file)
                case ast.Use() | ast.TimingDecl() | ast.InjectDecl():
                    pass
                case _:
                    raise TypeError(f"unknown declaration {d!r}")

    def _names_of(self, *kinds: str) -> list[str]:
        return [n for n, s in self.scope.symbols.items() if s.kind in kinds]

    def _lookup(self, name: ast.Name, *kinds: str, what: str) -> tuple[str, _Symbol]:
        parts = name.parts
        if len(parts) > 1 and parts[0] in self.scope.modules:
            sym = self.scope.symbols.get(".".join(parts[1:]))
            if sym is not None and sym.module == self.scope.modules[parts[0]] and sym.kind in kinds:
                return ".".join(parts[1:]), sym
        dotted = name.dotted
        sym = self.scope.symbols.get(dotted)
        if sym is None or sym.kind not in kinds:
            if sym is not None:
                self._fail("GN121", f"'{dotted}' is a {sym.kind}, not {what}", name.span,
                           notes=(Note(f"'{dotted}' is defined here", sym.span),))
            self._fail("GN120", f"unknown {what} '{dotted}'", name.span,
                       label=did_you_mean(dotted, self._names_of(*kinds)))
        return dotted, sym

    # ------------------------------------------------------------------ constants
    def _const_value(self, expr: ast.Expr, what: str = "a constant") -> Fraction | tuple[Fraction, ...]:
        match expr:
            case ast.Num(value=value):
                return value
            case ast.Inf():
                self._fail("GN130", "'inf' is only allowed as the upper bound of an interval", expr.span)
            case ast.Name():
                name, sym = self._lookup(expr, "const", "site", what=what)
                table = self.sites if sym.kind == "site" else self.constants
                if name not in table:
                    if name in self._failed:
                        raise _Skip  # its own error is reported already
                    if name in self._evaluating:
                        self._fail("GN131", f"'{name}' is defined in terms of itself", expr.span)
                    resolve_decl = self._site_decl if sym.kind == "site" else self._const_decl
                    self._guard(resolve_decl, sym.decl)
                    if name not in table:
                        raise _Skip
                return table[name].point if sym.kind == "site" else table[name]
            case ast.Point(items=items):
                values = [self._const_value(i, what) for i in items]
                if any(isinstance(v, tuple) for v in values):
                    self._fail("GN132", "a point's coordinates must be numbers", expr.span)
                return tuple(values)
            case ast.Neg(operand=operand):
                v = self._const_value(operand, what)
                return tuple(-x for x in v) if isinstance(v, tuple) else -v
            case ast.BinOp(op=op, left=left, right=right):
                a, b = self._const_value(left, what), self._const_value(right, what)
                return self._bounded(self._arith(op, a, b, expr.span), expr.span)
        raise TypeError(f"not an expression: {expr!r}")

    def _bounded(self, value, span):
        """Folded arithmetic stays within gnc's number limits (docs/language.md, lexical rules)."""
        if too_large(value):
            self._fail("GN007", "this expression's value is too large for gnc "
                       f"(more than {MAX_COMPUTED_BITS} bits in a numerator or denominator)", span)
        return value

    def _arith(self, op, a, b, span):
        if isinstance(a, tuple) or isinstance(b, tuple):
            if op in "+-" and isinstance(a, tuple) and isinstance(b, tuple) and len(a) == len(b):
                return tuple(x + y if op == "+" else x - y for x, y in zip(a, b))
            if op == "*" and isinstance(a, tuple) != isinstance(b, tuple):
                k, p = (b, a) if isinstance(a, tuple) else (a, b)
                return tuple(k * x for x in p)
            if op == "/" and isinstance(a, tuple) and not isinstance(b, tuple):
                if b == 0:
                    self._fail("GN133", "division by zero", span)
                return tuple(x / b for x in a)
            self._fail("GN132", f"cannot apply '{op}' to these points", span)
        if op == "+":
            return a + b
        if op == "-":
            return a - b
        if op == "*":
            return a * b
        if b == 0:
            self._fail("GN133", "division by zero", span)
        return a / b

    def _number(self, expr: ast.Expr, what: str = "a number") -> Fraction:
        v = self._const_value(expr)
        if isinstance(v, tuple):
            self._fail("GN134", f"expected {what}, found a point", expr.span)
        return v

    def _interval(self, interval: ast.Interval, allow_inf: bool = False) -> tuple[Fraction, Fraction | None]:
        lo = self._number(interval.lo, "a number (the lower bound)")
        if isinstance(interval.hi, ast.Inf) and allow_inf:
            hi = None
        else:
            hi = self._number(interval.hi, "a number (the upper bound)")
            if hi < lo:
                self._fail("GN135", f"empty interval: the lower bound {lo} exceeds the upper bound {hi}",
                           interval.span)
        return lo, hi

    # ------------------------------------------------------------------ declarations
    def _type_decl(self, d: ast.TypeDecl) -> None:
        self.types[d.name] = self._domain(d.body, d.name)

    def _domain(self, body: ast.TypeRef, name: str | None) -> ir.Domain:
        match body:
            case ast.LevelsType(levels=levels):
                if name is None:
                    self._fail("GN136", "declare level types with 'type NAME = levels ...'", body.span)
                seen = set()
                for level in levels:
                    if level in seen:
                        self._fail("GN137", f"level '{level}' is listed twice", body.span)
                    seen.add(level)
                if len(levels) < 2:
                    self._fail("GN137", "a level type needs at least two levels", body.span)
                return ir.LevelType(name, levels, span=body.span)
            case ast.VectorType(components=components):
                if len(set(components)) != len(components):
                    self._fail("GN137", "a vector's components must have different names", body.span)
                return ir.VectorDomain(name, components, span=body.span)
            case ast.RealType():
                return ir.RealDomain(name, span=body.span)
            case ast.NamedType(name=ref):
                type_name, _ = self._lookup(ref, "type", what="type")
                if type_name not in self.types:
                    raise _Skip
                return self.types[type_name]
        raise TypeError(f"not a type: {body!r}")

    def _evaluate_decl(self, name: str, expr: ast.Expr, what: str):
        """Evaluate a constant or site's expression once (forward references allowed, cycles not)."""
        self._evaluating.add(name)
        try:
            return self._const_value(expr, what)
        except _Skip:
            self._failed.add(name)
            raise
        finally:
            self._evaluating.discard(name)

    def _const_decl(self, d: ast.ConstDecl) -> None:
        if d.name in self.constants or d.name in self._failed:
            return
        value = self._evaluate_decl(d.name, d.value, "a constant")
        if isinstance(value, tuple):
            self._failed.add(d.name)
            self._fail("GN134", "a constant is a number; declare points with 'site'", d.value.span)
        self.constants[d.name] = value

    def _site_decl(self, d: ast.SiteDecl) -> None:
        if d.name in self.sites or d.name in self._failed:
            return
        value = self._evaluate_decl(d.name, d.value, "a constant or site")
        if not isinstance(value, tuple):
            value = (value,)
        self.sites[d.name] = ir.Site(d.name, value, span=d.span)

    def _sensor_decl(self, d: ast.SensorDecl) -> None:
        if d.kind not in SENSOR_KINDS:
            self._fail("GN138", f"unknown sensor kind '{d.kind}' (the runtime has: {', '.join(SENSOR_KINDS)})",
                       d.span, label=did_you_mean(d.kind, SENSOR_KINDS))
        self.sensors[d.name] = ir.Sensor(d.name, d.kind, self._options(d.args), span=d.span)

    def _options(self, args) -> tuple[tuple[str, Fraction | str], ...]:
        """Keyword options of a runtime binding: a number, or a word (``mode = scan``: a name that
        is not a declared constant or site); the runtime checks names and values."""
        out = []
        for arg in args:
            v = arg.value
            if isinstance(v, ast.Name) and len(v.parts) == 1 and v.parts[0] not in self.scope.symbols:
                out.append((arg.name, v.parts[0]))
            else:
                out.append((arg.name, self._number(v)))
        return tuple(out)

    def _inject_decl(self, d: ast.InjectDecl) -> ir.Inject:
        args = [a for a in d.call.args if not isinstance(a, ast.Arg)]
        if len(args) != len(d.call.args) or len(args) > 1:
            self._fail("GN190", "an injection takes at most one argument, its severity: "
                       "'inject ladar_drift(1/50) at 10'", d.call.span)
        severity = self._number(args[0], "a number (the severity)") if args else None
        at = self._number(d.at, "a number (the injection time, s)")
        return ir.Inject(d.call.func.dotted, severity, at, span=d.span)

    def _param_item(self, item: ast.ParamItem) -> None:
        lo = hi = None
        if item.range is not None:
            lo, hi = self._interval(item.range, allow_inf=True)
        for name in item.names:
            self.params[name] = ir.Parameter(name, lo, hi, span=item.span)

    def _state_decl(self, d: ast.StateDecl, file: str) -> None:
        domain = self._domain(d.type, None)
        speed = rate = estimator = controller = initial = None
        for clause in d.clauses:
            try:
                match clause.kind:
                    case "speed":
                        if not (isinstance(domain, ir.VectorDomain) and d.category == "controllable"):
                            self._fail("GN140", "'speed in' bounds a controllable vector state variable",
                                       clause.span)
                        speed = self._interval(clause.value)
                        if speed[0] < 0:
                            self._fail("GN140", "a speed bound cannot be negative", clause.span)
                    case "rate":
                        if not (isinstance(domain, ir.RealDomain) and d.category == "controllable"):
                            self._fail("GN140", "'rate in' bounds a controllable scalar (real) state variable",
                                       clause.span, help="use 'speed in' for vectors")
                        rate = self._interval(clause.value)
                    case "estimated" | "controlled":
                        binding = self._binding(clause.value)
                        if clause.kind == "estimated":
                            estimator = binding
                        else:
                            if d.category != "controllable":
                                self._fail("GN140", "only controllable state variables have a controller",
                                           clause.span)
                            controller = binding
                    case "initially":
                        initial = self._initial(clause.value, domain)
            except _Skip:
                continue
        if d.category == "dependent" and d.rule is None:
            self.bag.error("GN141", "a dependent state variable needs a rule ('= ...')", d.span)
        if d.category != "dependent" and d.rule is not None:
            self.bag.error("GN142", f"only dependent state variables have a rule; '{d.names[0]}' is {d.category}",
                           d.rule.span)
        for name in d.names:
            self.states[name] = ir.StateVar(name, d.category, domain, speed, rate, estimator, controller,
                                            initial, None, module=file, span=d.span)

    def _binding(self, call: ast.Call) -> ir.Binding:
        args = []
        for a in call.args:
            if isinstance(a, ast.Arg):
                continue
            if not isinstance(a, ast.Name):
                self._fail("GN139", "binding arguments are sensor or state variable names", getattr(a, "span", None))
            name, _ = self._lookup(a, "sensor", "state", what="sensor or state variable")
            args.append(name)
        options = self._options([a for a in call.args if isinstance(a, ast.Arg)])
        return ir.Binding(call.func.dotted, tuple(args), options, span=call.span)

    def _initial(self, expr: ast.Expr, domain: ir.Domain):
        if isinstance(domain, ir.LevelType):
            if not (isinstance(expr, ast.Name) and len(expr.parts) == 1 and expr.parts[0] in domain.levels):
                self._fail("GN143", f"the initial value must be a level of {domain.name}", expr.span,
                           label=did_you_mean(getattr(expr, "dotted", ""), domain.levels))
            return expr.parts[0]
        value = self._const_value(expr, "a constant or site")
        if not isinstance(value, tuple):
            value = (value,)
        width = len(domain.components) if isinstance(domain, ir.VectorDomain) else 1
        if len(value) != width:
            self._fail("GN144", f"the initial value has {len(value)} coordinates, the domain {width}", expr.span)
        return value

    def _declare_clock(self, item: ast.DegradeItem) -> None:
        for part in item.parts or ():
            if isinstance(part, ast.DegradeInit):
                self.clocks.setdefault(part.var, item.state)

    def _dependent_rule(self, d: ast.StateDecl) -> None:
        for name in d.names:
            var = self.states.get(name)
            if var is None or d.rule is None:
                return
            if isinstance(d.rule, ast.RuleTable):
                if not isinstance(var.domain, ir.LevelType):
                    self._fail("GN145", "a rule table defines a discrete (levels) variable", d.rule.span)
                cases = []
                for case in d.rule.cases:
                    if case.level not in var.domain.levels:
                        self.bag.error("GN151", f"'{case.level}' is not a level of {var.domain.name}", case.span,
                                       label=did_you_mean(case.level, var.domain.levels))
                        continue
                    when = self._guard(self._condition, case.cond) if case.cond is not None else None
                    if case.cond is not None and when is None:
                        continue
                    cases.append(ir.RuleCase(case.level, when, span=case.span))
                rule: tuple[ir.RuleCase, ...] | ir.LinExpr = tuple(cases)
            else:
                if isinstance(var.domain, ir.LevelType):
                    self._fail("GN145", "a discrete dependent variable is defined by a rule table "
                               "('LEVEL if COND ... LEVEL otherwise')", d.rule.span)
                rule = self._linexpr(d.rule)
            self.states[name] = ir.StateVar(var.name, var.category, var.domain, var.speed, var.rate, var.estimator,
                                            var.controller, var.initial, rule, module=var.module, span=var.span)

    def _check_dependent_cycles(self) -> None:
        graph = DiGraph()
        for var in self.states.values():
            if var.rule is None:
                continue
            if isinstance(var.rule, ir.LinExpr):
                deps = {v.split(".")[0] for v in var.rule.variables}
            else:
                deps = set().union(*(ir.condition_vars(c.when) for c in var.rule if c.when is not None))
            for dep in deps:
                graph.add_edge(var.name, dep)
        cycle = find_cycle(graph)
        if cycle is None:
            return
        names = [a for a, _ in cycle] + [cycle[0][0]]
        self.bag.error("GN146", "dependent state variables are defined in a cycle: " + " -> ".join(names),
                       self.states[names[0]].span)

    # ------------------------------------------------------------------ conditions
    def _level_type_of(self, name: ast.Name) -> tuple[str, ir.LevelType] | None:
        sym = self.scope.symbols.get(name.dotted)
        if sym is None and len(name.parts) > 1 and name.parts[0] in self.scope.modules:
            sym = self.scope.symbols.get(".".join(name.parts[1:]))
            name = ast.Name(name.parts[1:], span=name.span)
        if sym is not None and sym.kind == "state":
            var = self.states.get(name.dotted)
            if var is None:
                raise _Skip
            if isinstance(var.domain, ir.LevelType):
                return var.name, var.domain
        return None

    def _condition(self, cond: ast.Cond, focus: ir.StateVar | None = None) -> ir.Condition:
        """Resolve a condition; ``focus``: the variable whose components may be named bare (x, y)."""
        match cond:
            case ast.TrueCond():
                return ir.Always(span=cond.span)
            case ast.SafingCond():
                return ir.Safing(span=cond.span)
            case ast.Active(goal=goal):
                if goal not in self.scope.symbols or self.scope.symbols[goal].kind != "goal":
                    self._fail("GN125", f"unknown goal '{goal}'", cond.span,
                               label=did_you_mean(goal, self._names_of("goal")))
                return ir.GoalActive(goal, span=cond.span)
            case ast.Not(item=item):
                return ir.Negation(self._condition(item, focus), span=cond.span)
            case ast.BoolOp(op=op, items=items):
                resolved = []
                failed = False
                for item in items:
                    r = self._guard(self._condition, item, focus)
                    failed |= r is None
                    resolved.append(r)
                if failed:
                    raise _Skip
                node = ir.AllOf if op == "and" else ir.AnyOf
                return node(tuple(resolved), span=cond.span)
            case ast.Member(expr=expr, levels=levels):
                if not isinstance(expr, ast.Name) or (found := self._level_type_of(expr)) is None:
                    self._fail("GN170", "'in {...}' tests a discrete (levels) state variable", cond.span)
                var, ltype = found
                for level in levels:
                    if level not in ltype.levels:
                        self._fail("GN151", f"'{level}' is not a level of {ltype.name} (the type of '{var}')",
                                   cond.span, label=did_you_mean(level, ltype.levels))
                return ir.LevelIn(var, frozenset(levels), span=cond.span)
            case ast.Compare(left=left, op=op, right=right):
                return self._compare(left, op, right, cond.span, focus)
        raise TypeError(f"not a condition: {cond!r}")

    def _compare(self, left, op, right, span, focus) -> ir.Condition:
        op = "=" if op == "==" else op  # the IR's relations (gnc.ir.linear): '=' for the language's '=='
        lt = self._level_type_of(left) if isinstance(left, ast.Name) else None
        rt = self._level_type_of(right) if isinstance(right, ast.Name) else None
        if lt and rt:
            self._fail("GN171", f"cannot compare two state variables ('{lt[0]}' and '{rt[0]}'); "
                       "compare a variable with a level", span)
        if rt and not lt:
            left, right, op, lt = right, left, CONVERSE[op], rt
        if lt:
            var, ltype = lt
            if not (isinstance(right, ast.Name) and len(right.parts) == 1):
                self._fail("GN172", f"'{var}' is a {ltype.name}; compare it with one of its levels "
                           f"({', '.join(ltype.levels)})", span)
            level = right.parts[0]
            if level not in ltype.levels:
                owner = next((t.name for t in self.types.values()
                              if isinstance(t, ir.LevelType) and level in t.levels), None)
                why = (f"'{level}' is a level of {owner}, not of {ltype.name} (the type of '{var}')"
                       if owner else f"'{level}' is not a level of {ltype.name} (the type of '{var}')")
                self._fail("GN151", why, right.span, label=did_you_mean(level, ltype.levels))
            rank = ltype.rank(level)
            allowed = {
                "=": lambda r: r == rank,
                "!=": lambda r: r != rank,
                "<": lambda r: r < rank,
                "<=": lambda r: r <= rank,
                ">": lambda r: r > rank,
                ">=": lambda r: r >= rank,
            }[op]
            return ir.LevelIn(var, frozenset(l for i, l in enumerate(ltype.levels) if allowed(i)), span=span)
        expr = self._linexpr(left, focus) - self._linexpr(right, focus)
        return ir.Linear(_normalise(expr, op, span), span=span)

    def _linexpr(self, expr: ast.Expr, focus: ir.StateVar | None = None) -> ir.LinExpr:
        match expr:
            case ast.Num(value=value):
                return ir.LinExpr.constant(value)
            case ast.Inf():
                self._fail("GN130", "'inf' is only allowed as the upper bound of an interval", expr.span)
            case ast.Name():
                return self._linear_name(expr, focus)
            case ast.Neg(operand=operand):
                return -self._linexpr(operand, focus)
            case ast.BinOp(op=op, left=left, right=right):
                a, b = self._linexpr(left, focus), self._linexpr(right, focus)
                result = self._linear_arith(op, a, b, expr)
                self._bounded((result.const,) + tuple(c for _, c in result.coeffs), expr.span)
                return result
            case ast.Point():
                self._fail("GN134", "a point cannot appear in a linear constraint; compare its coordinates",
                           expr.span)
        raise TypeError(f"not an expression: {expr!r}")

    def _linear_arith(self, op, a, b, expr):
        if op == "+":
            return a + b
        if op == "-":
            return a - b
        if op == "*":
            if a.is_constant():
                return b * a.const
            if b.is_constant():
                return a * b.const
            self._fail("GN173", "only linear expressions are allowed (a product of two variables)",
                       expr.span)
        if not b.is_constant():
            self._fail("GN173", "only linear expressions are allowed (division by a variable)", expr.span)
        if b.const == 0:
            self._fail("GN133", "division by zero", expr.span)
        return a * (1 / b.const)

    def _linear_name(self, name: ast.Name, focus: ir.StateVar | None) -> ir.LinExpr:
        parts = name.parts
        if focus is not None and len(parts) == 1 and f"{focus.name}.{parts[0]}" in focus.components:
            return ir.LinExpr.var(f"{focus.name}.{parts[0]}")
        if parts[0] in self.clocks and len(parts) == 1:
            return ir.LinExpr.var(f"{self.clocks[parts[0]]}.{parts[0]}")
        if parts[0] in self.params and len(parts) == 1:
            return ir.LinExpr.var(parts[0])
        if parts[0] in self._failed and len(parts) == 1:
            raise _Skip  # a constant whose own error is reported already
        if parts[0] in self.constants and len(parts) == 1:
            return ir.LinExpr.constant(self.constants[parts[0]])
        if parts[0] in self.states:
            var = self.states[parts[0]]
            if len(parts) == 1 and isinstance(var.domain, ir.RealDomain):
                return ir.LinExpr.var(var.name)
            if len(parts) == 2 and f"{var.name}.{parts[1]}" in var.components:
                return ir.LinExpr.var(f"{var.name}.{parts[1]}")
            if isinstance(var.domain, ir.VectorDomain):
                self._fail("GN174", f"'{var.name}' is a vector; name a component "
                           f"({', '.join(var.domain.components)})", name.span,
                           label=did_you_mean(parts[-1], var.domain.components) if len(parts) > 1 else None)
            self._fail("GN172", f"'{var.name}' is discrete; compare it with one of its levels", name.span)
        sym = self.scope.symbols.get(name.dotted)
        if sym is not None and sym.kind == "site":
            self._fail("GN134", "a site is a point; compare its coordinates with a component", name.span)
        candidates = list(self.constants) + list(self.params) + list(self.clocks) + list(self.states)
        candidates += [c for v in self.states.values() for c in v.components]
        if focus is not None and isinstance(focus.domain, ir.VectorDomain):
            candidates += list(focus.domain.components)
        self._fail("GN120", f"unknown name '{name.dotted}'", name.span, label=did_you_mean(name.dotted, candidates))

    # ------------------------------------------------------------------ goals
    def _goal_decl(self, d: ast.GoalDecl) -> None:
        if d.state not in self.states:
            sym = self.scope.symbols.get(d.state)
            if sym is not None:
                self._fail("GN121", f"'{d.state}' is a {sym.kind}, not a state variable", d.state_span,
                           notes=(Note(f"'{d.state}' is defined here", sym.span),))
            self._fail("GN124", f"goal '{d.name}' constrains an undeclared state variable '{d.state}'",
                       d.state_span, label=did_you_mean(d.state, self._names_of("state")))
        var = self.states[d.state]
        constraint = self._goal_constraint(d, var)
        tactics: list[ir.Tactic] = []
        during: list[str] = []
        before: list[str] = []
        duration = None
        on_fail = "safe"
        elaborates_seen: ast.Elaborates | None = None
        for clause in d.clauses:
            try:
                match clause:
                    case ast.Elaborates(body=body):
                        if elaborates_seen is not None or any(t.explicit for t in tactics):
                            self._fail("GN160", "a goal either 'elaborates' once or lists its 'tactic's",
                                       clause.span)
                        elaborates_seen = clause
                        tactics.append(ir.Tactic(1, self._elaboration(body), None, explicit=False, span=clause.span))
                    case ast.TacticClause(body=body, guard=guard):
                        if elaborates_seen is not None:
                            self._fail("GN160", "a goal either 'elaborates' once or lists its 'tactic's",
                                       clause.span, notes=(Note("'elaborates' is here", elaborates_seen.span),))
                        g = self._condition(guard) if guard is not None else None
                        tactics.append(ir.Tactic(len(tactics) + 1, self._elaboration(body), g, span=clause.span))
                    case ast.During(cond=cond):
                        during += self._implicit_goals(d, "during", cond, len(during))
                    case ast.Before(cond=cond):
                        before += self._implicit_goals(d, "before", cond, len(before))
                    case ast.Duration(interval=interval):
                        if duration is not None:
                            self._fail("GN162", "a goal has one duration", clause.span)
                        duration = self._interval(interval, allow_inf=True)
                        if duration[0] < 0:
                            self._fail("GN162", "a duration cannot be negative", clause.span)
                    case ast.OnFail(action=action):
                        on_fail = action
            except _Skip:
                continue
        if d.kind == "achieve" and isinstance(constraint, ir.Unconstrained) and not tactics:
            self.bag.error("GN153", f"achieve goal '{d.name}' has nothing to achieve: give it a constraint "
                           "('at ...', a level) or an elaboration", d.span)
        self._rename_implicit(d.name, "during", during)
        self._rename_implicit(d.name, "before", before)
        if on_fail != "safe":  # a goal's fault response covers its concurrent conditions too
            from dataclasses import replace

            for name in self._final_names(d.name, "during", during) + self._final_names(d.name, "before", before):
                self.implicit[name] = replace(self.implicit[name], on_fail=on_fail)
        self.goals[d.name] = ir.Goal(d.name, d.kind, var.name, constraint, tuple(tactics),
                                     tuple(self._final_names(d.name, "during", during)),
                                     tuple(self._final_names(d.name, "before", before)),
                                     duration, on_fail, span=d.span)

    def _goal_constraint(self, d: ast.GoalDecl, var: ir.StateVar) -> ir.GoalConstraint:
        c = d.constraint
        match c:
            case None:
                return ir.Unconstrained(span=d.span)
            case ast.AtConstraint(target=target, within=within, tolerance=tolerance):
                if var.is_discrete:
                    self._fail("GN150", f"'{var.name}' is discrete; constrain it with a level "
                               f"(e.g. '>= {var.domain.levels[-1]}')", c.span)
                site = target.dotted if isinstance(target, ast.Name) and target.dotted in self.sites else None
                value = self._const_value(target, "a site or a point")
                point = value if isinstance(value, tuple) else (value,)
                width = len(var.components)
                if len(point) != width:
                    self._fail("GN150", f"'{var.name}' has {width} component(s); the target has {len(point)}",
                               target.span)
                corridor = self._number(within, "a distance") if within is not None else None
                if corridor is not None and corridor <= 0:
                    self._fail("GN152", "a corridor half-width must be positive", within.span)
                tol = self._number(tolerance, "a distance") if tolerance is not None else DEFAULT_TOLERANCE
                if tol <= 0:
                    self._fail("GN152", "a tolerance must be positive", tolerance.span)
                return ir.AtPoint(tuple(point), site, corridor, tol, span=c.span)
            case ast.OnRoute():
                if not isinstance(var.domain, ir.VectorDomain):
                    self._fail("GN150", "'on route' constrains a vector state variable (a position)", c.span)
                return ir.OnRoute(span=c.span)
            case ast.InLevels(levels=levels):
                ltype = self._require_levels(var, c.span)
                for level in levels:
                    if level not in ltype.levels:
                        self._fail("GN151", f"'{level}' is not a level of {ltype.name}", c.span,
                                   label=did_you_mean(level, ltype.levels))
                return ir.LevelSet(frozenset(levels), span=c.span)
            case ast.LevelCmp(op=op, level=level):
                self._require_levels(var, c.span)
                cond = self._compare(ast.Name((var.name,), span=d.state_span), op,
                                     ast.Name((level,), span=c.span), c.span, None)
                return ir.LevelSet(cond.allowed, span=c.span)
            case ast.Where(cond=cond):
                if var.is_discrete:
                    self._fail("GN150", f"'{var.name}' is discrete; constrain it with a level", c.span)
                resolved = self._condition(cond, focus=var)
                return ir.Region(self._convex(resolved, var, c.span), span=c.span)
        raise TypeError(f"not a constraint: {c!r}")

    def _require_levels(self, var: ir.StateVar, span) -> ir.LevelType:
        if not isinstance(var.domain, ir.LevelType):
            self._fail("GN150", f"'{var.name}' is continuous; a level constraint needs a levels variable", span)
        return var.domain

    def _convex(self, cond: ir.Condition, var: ir.StateVar, span) -> tuple[ir.LinCon, ...]:
        match cond:
            case ir.Linear(constraint=con):
                if con.op == "!=":
                    self._fail("GN154", "'!=' does not describe a convex region", cond.span)
                foreign = {v for v in con.expr.variables if v not in var.components and v not in self.params}
                if foreign:
                    self._fail("GN154", f"a region of '{var.name}' may only mention its components "
                               f"(found {', '.join(sorted(foreign))})", cond.span)
                return (con,)
            case ir.AllOf(items=items):
                return tuple(c for item in items for c in self._convex(item, var, span))
            case ir.Always():
                return ()
        self._fail("GN154", "a region is a conjunction ('and') of linear comparisons", span)

    def _implicit_goals(self, d: ast.GoalDecl, origin: str, cond: ast.Cond, offset: int) -> list[str]:
        resolved = self._condition(cond)
        conjuncts = list(resolved.items) if isinstance(resolved, ir.AllOf) else [resolved]
        by_var: dict[str, list[ir.Condition]] = {}
        for conj in conjuncts:
            names = ir.condition_vars(conj)
            if len(names) != 1 or isinstance(conj, (ir.GoalActive, ir.Safing)):
                self._fail("GN161", f"each part of a '{origin}' condition must constrain exactly one state "
                           "variable (split it with 'and')", conj.span or cond.span)
            by_var.setdefault(next(iter(names)), []).append(conj)
        made = []
        for var_name, conds in by_var.items():
            var = self.states[var_name]
            if isinstance(var.domain, ir.LevelType):
                allowed = frozenset(l for l in var.domain.levels if all(_level_holds(c, var_name, l) for c in conds))
                constraint: ir.GoalConstraint = ir.LevelSet(allowed, span=cond.span)
            else:
                regions = [c for conj in conds for c in self._convex(conj, var, cond.span)]
                constraint = ir.Region(tuple(regions), span=cond.span)
            name = f"{d.name}.{origin}#{offset + len(made) + 1}"
            self.implicit[name] = ir.Goal(name, "maintain", var_name, constraint, origin=origin, owner=d.name,
                                          span=cond.span)
            made.append(name)
        return made

    def _final_names(self, owner: str, origin: str, names: list[str]) -> list[str]:
        if len(names) == 1:
            return [f"{owner}.{origin}"]
        return [f"{owner}.{origin}{i + 1}" for i in range(len(names))]

    def _rename_implicit(self, owner: str, origin: str, names: list[str]) -> None:
        from dataclasses import replace

        for old, new in zip(names, self._final_names(owner, origin, names)):
            goal = self.implicit.pop(old)
            self.implicit[new] = replace(goal, name=new)

    def _elaboration(self, e: ast.Elab) -> ir.Elaboration:
        match e:
            case ast.ERef(name=name):
                sym = self.scope.symbols.get(name)
                if sym is None or sym.kind != "goal":
                    if sym is not None:
                        self._fail("GN121", f"'{name}' is a {sym.kind}, not a goal", e.span)
                    self._fail("GN125", f"unknown goal '{name}'", e.span,
                               label=did_you_mean(name, self._names_of("goal")))
                return ir.Ref(name, span=e.span)
            case ast.ESeq(items=items):
                return ir.Seq(tuple(self._elaboration(i) for i in items), span=e.span)
            case ast.EPar(items=items):
                return ir.Par(tuple(self._elaboration(i) for i in items), span=e.span)
        raise TypeError(f"not an elaboration: {e!r}")

    def _check_tree(self, goal_decls: list[ast.GoalDecl]) -> list[str]:
        parent: dict[str, tuple[str, Span | None]] = {}
        graph = DiGraph()
        for goal in self.goals.values():
            graph.add_node(goal.name)
            for tactic in goal.tactics:
                for ref in _refs(tactic.body):
                    graph.add_edge(goal.name, ref.goal)
                    if ref.goal in parent:
                        first_parent, first_span = parent[ref.goal]
                        where = "twice" if first_parent == goal.name else f"by both '{first_parent}' and '{goal.name}'"
                        self.bag.error("GN126", f"goal '{ref.goal}' is elaborated {where}", ref.span,
                                       notes=(Note("first elaborated here", first_span),),
                                       help="a goal has one place in the network; declare another goal for the "
                                            "second use")
                    else:
                        parent[ref.goal] = (goal.name, ref.span)
        cycle = find_cycle(graph)
        if cycle:
            names = [a for a, _ in cycle] + [cycle[0][0]]
            self.bag.error("GN127", "goals elaborate each other in a cycle: " + " -> ".join(names),
                           self.goals[names[0]].span)
            return []
        return [d.name for d in goal_decls if d.name in self.goals and d.name not in parent]

    def _timing_decl(self, d: ast.TimingDecl) -> ir.Timing:
        points = []
        for ref in (d.source, d.target):
            if ref.goal not in self.goals:
                sym = self.scope.symbols.get(ref.goal)
                if sym is not None and sym.kind == "goal":
                    raise _Skip  # a declared goal whose own error is reported already
                self._fail("GN125", f"unknown goal '{ref.goal}'", ref.span,
                           label=did_you_mean(ref.goal, self._names_of("goal")))
            points.append(ir.TimePoint(ref.kind, ref.goal))
        lo, hi = self._interval(d.interval, allow_inf=True)
        return ir.Timing(points[0], points[1], lo, hi, span=d.span)

    # ------------------------------------------------------------------ verify
    def _degrade_item(self, item: ast.DegradeItem) -> ir.Degradation:
        var = self.states.get(item.state)
        if var is None:
            self._fail("GN124", f"unknown state variable '{item.state}'", item.state_span,
                       label=did_you_mean(item.state, self._names_of("state")))
        if not isinstance(var.domain, ir.LevelType) or var.category == "controllable":
            self._fail("GN180", f"degradation models describe discrete uncontrollable or dependent variables; "
                       f"'{var.name}' is {var.category}", item.state_span)
        if item.parts is None:
            return ir.AnytimeDegradation(var.name, span=item.span)
        steps, rates, inits = [], [], []
        for part in item.parts:
            match part:
                case ast.DegradeStep():
                    steps.append(part)
                case ast.DegradeRate():
                    rates.append(part)
                case ast.DegradeInit():
                    inits.append(part)
        if len(inits) != 1 or len(rates) != 1:
            self._fail("GN182", "a threshold degradation needs one clock: its rate ('ds in [a, b]') and its "
                       "initial value ('s = v initially')", item.span)
        clock = inits[0].var
        if rates[0].name != "d" + clock:
            self._fail("GN182", f"the rate of clock '{clock}' is written 'd{clock} in [...]'", rates[0].span)
        lo, hi = self._interval(rates[0].interval)
        initial = self._number(inits[0].value)
        levels = var.domain.levels
        out = []
        for step in steps:
            for level in (step.source, step.target):
                if level not in levels:
                    self._fail("GN151", f"'{level}' is not a level of {var.domain.name}", step.span,
                               label=did_you_mean(level, levels))
            if levels.index(step.target) >= levels.index(step.source):
                self._fail("GN181", f"a degradation lowers the level: {step.source} -> {step.target} does not",
                           step.span)
            if step.var != clock:
                self._fail("GN182", f"the step reads '{step.var}', but the clock is '{clock}'", step.span)
            if step.op not in (">=", ">"):
                self._fail("GN182", "a step fires when the clock rises to its threshold ('>=' or '>')", step.span)
            threshold = self._linexpr(step.threshold)
            if any(v not in self.params for v in threshold.variables):
                self._fail("GN182", "a threshold is a constant or a linear expression of parameters",
                           step.threshold.span)
            out.append(ir.ThresholdStep(step.source, step.target, step.op, threshold, span=step.span))
        return ir.ThresholdDegradation(var.name, clock, (lo, hi), initial, tuple(out), span=item.span)

    def _unsafe_item(self, item: ast.UnsafeItem, index: int) -> ir.UnsafeSet:
        return ir.UnsafeSet(item.name or f"unsafe{index}", self._condition(item.cond), span=item.span)


def _refs(e: ir.Elaboration):
    match e:
        case ir.Ref():
            yield e
        case ir.Seq(items=items) | ir.Par(items=items):
            for i in items:
                yield from _refs(i)


def _level_holds(cond: ir.Condition, var: str, level: str) -> bool:
    match cond:
        case ir.LevelIn(var=v, allowed=allowed):
            return level in allowed if v == var else True
        case ir.AllOf(items=items):
            return all(_level_holds(i, var, level) for i in items)
        case ir.AnyOf(items=items):
            return any(_level_holds(i, var, level) for i in items)
        case ir.Negation(item=item):
            return not _level_holds(item, var, level)
        case ir.Always():
            return True
    raise TypeError(f"not a level condition: {cond!r}")


def _normalise(expr: ir.LinExpr, op: str, span) -> ir.LinCon:
    """``expr op 0`` with op in {<=, <, =, !=}, by negating for > and >=."""
    if op in (">", ">="):
        return ir.LinCon(-expr, "<" if op == ">" else "<=", span=span)
    return ir.LinCon(expr, op, span=span)
