"""Every diagnostic code gnc emits, with its one-line meaning and a longer explanation.

``GNxxx`` codes are those of goal networks (``0xx`` reading and syntax, ``1xx`` names and types,
``2xx`` the restrictions of the paper's Section IV, ``3xx`` the lowering and the targets, ``9xx``
files, options and packages), ``HYxxx`` those of HyTech models and of the reachability question
(``0xx`` syntax, ``1xx`` the model, ``2xx`` the answer's trust), ``RTxxx`` those of the runtime
(faults, bindings, campaigns, scenarios, the flight envelope).  ``gnc explain CODE`` prints an
entry; a test keeps this table and the codes used in the source the same set.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Code:
    code: str
    summary: str  #: one line
    explanation: str  #: a paragraph: what happened and what to do


# code | one-line meaning, then the explanation on the indented lines that follow
_TABLE = """
GN001 | a character that is not part of the language
    The lexer met a character that starts no token (a stray symbol, a non-ASCII letter in a name).
    Names are ASCII letters, digits and underscores; comments start with '#'.
GN002 | an unexpected token, or an unfinished declaration
    The parser expected something else at this point; the message lists what would fit, with hints
    for '=' where '==' is meant and for misspelt keywords.  Every broken declaration reports its
    first error, and parsing resumes at the next declaration keyword.
GN003 | unexpected end of file
    The file ends inside a declaration (an unclosed parenthesis, a goal without its constraint).
GN004 | levels not listed lowest first with '<'
    A levels type lists its levels in increasing order separated by '<', e.g.
    'type Health = levels FAILED < POOR < FAIR < GOOD'.
GN005 | nesting deeper than gnc's limit
    Parentheses and arithmetic may nest at most 200 levels (flat 'then'/'with'/'and'/'or' chains do
    not count).  Split the expression or the elaboration into named parts.
GN006 | a number literal beyond the limits
    A literal has at most 1000 digits and an exponent between -1000 and 1000, so every later pass
    computes with it exactly in bounded time.
GN007 | a folded constant too large
    Constant folding produced a rational with more than 13,000 bits in its numerator or
    denominator.  Use smaller constants or a coarser scale.
GN008 | a goal tree deeper than gnc's limit
    Goal trees are at most 1000 goals deep (root = 1), because every later pass walks them.
    A sequence 'A then B then C' is one level deep: flatten the tree.
GN101 | module not found
    'use NAME' looks for NAME.gn in the using file's folder, then in the standard library
    ('use a.b' is a/b.gn).  Check the spelling or put the module beside the file.
GN102 | modules use each other in a cycle
    A module may not use itself, directly or through others; the message shows the chain.
    Move the shared declarations into a third module.
GN110 | a name defined twice
    Every constant, site, type, state variable, sensor, parameter and goal has one definition in the
    program (across its modules); the note points at the first one.
GN120 | unknown name
    A constant, site, type, parameter, component or state variable that is not declared (the label
    suggests a close name).  Declare it, or correct the spelling.
GN121 | a name of the wrong kind
    The name exists but means something else here (a site where a state variable is expected, a
    goal where a number is expected).
GN124 | a goal or degradation on an undeclared state variable
    Goals and degradation models constrain a declared state variable ('state NAME : ...').
GN125 | unknown goal
    An elaboration, a 'timing' constraint or 'active(...)' names a goal that is not declared.
GN126 | a goal elaborated twice
    A goal has one parent and appears once in its elaboration; to do the same thing twice, declare
    two goals.
GN127 | goals elaborate each other in a cycle
    The elaborations must form trees; the message shows the cycle.
GN130 | 'inf' outside an interval's upper bound
    'inf' only closes an interval on the right, as in 'duration [5, inf]'.
GN131 | a constant defined in terms of itself
    Constants may refer to each other in any order, but not in a cycle.
GN132 | ill-typed point arithmetic
    Points add and subtract and scale by numbers; a point inside a point or a product of two
    points has no meaning.
GN133 | division by zero
    A constant expression divides by a value that is zero.
GN134 | a point where a number is expected, or the reverse
    A site or point was used where a number is expected (compare its coordinates instead), or a
    number where a point is expected.
GN135 | an empty interval
    An interval [lo, hi] needs lo <= hi.
GN136 | an inline levels type
    Declare a levels type with 'type NAME = levels ...' and use its name.
GN137 | a malformed type
    A levels type needs at least two distinct levels; a vector type distinct components.
GN138 | an unknown sensor kind
    A sensor is one of the runtime's kinds (dgps, ladar, odometry).
GN139 | a binding argument that is not a sensor or state-variable name
    'measured by' and 'controlled by' take the names of declared sensors or state variables.
GN140 | a misplaced state clause or a negative speed
    'speed in' and 'controlled by' belong to controllable variables, 'rate in' to real ones; a
    speed bound is >= 0.
GN141 | a dependent state variable without a rule
    A dependent variable is computed from others: give it its rule ('= expression' or a table).
GN142 | a rule on a variable that is not dependent
    Only a dependent variable has a rule; make the variable dependent or drop the rule.
GN143 | an initial value that is not a level of the variable's type
    The 'initially' value of a levels variable is one of its levels.
GN144 | an initial value of the wrong width
    The 'initially' value of a vector variable has one coordinate per component.
GN145 | a rule of the wrong form
    A discrete dependent variable has a table of cases ('LEVEL if condition ... otherwise'); a
    continuous one a linear expression.
GN146 | dependent variables defined in a cycle
    The rules of dependent variables may not depend on each other in a cycle.
GN150 | a constraint that does not fit the variable's domain
    A goal's constraint must fit its variable: a point of the right width for a vector, a level for
    a levels variable, a region of its components for a continuous one.
GN151 | a level that is not of the variable's type
    The level belongs to another type, or to none (the label suggests a close one).
GN152 | a non-positive corridor or tolerance
    A corridor width and a tolerance ('within ...', 'tolerance ...') are > 0.
GN153 | an achieve goal with nothing to achieve
    An achieve goal needs a constraint ('at ...', a level) or an elaboration.
GN154 | a region that is not a convex conjunction of linear comparisons of the variable
    A region is an 'and' of linear comparisons (not '!=', not 'or') over the variable's own
    components and parameters.
GN160 | both elaborates and tactic, or two elaborates
    A goal is elaborated one way: one 'elaborates' clause, or one or more 'tactic' clauses.
GN161 | a during/before conjunct that does not constrain exactly one state variable
    Each conjunct of 'during' and 'before' becomes an implicit goal on one state variable.
GN162 | two durations, or a negative one
    A goal has at most one 'duration [lo, hi]' with 0 <= lo.
GN170 | 'in {...}' on a continuous variable
    Membership in a set of levels tests a levels variable; compare a continuous one instead.
GN171 | a comparison of two state variables
    Compare a levels variable with one of its levels, not with another variable.
GN172 | a discrete variable compared with something other than one of its levels
    A levels variable is compared with a level of its own type.
GN173 | a non-linear expression
    Expressions are linear: no product of two variables, no division by a variable.
GN174 | a vector variable used without a component
    Name a component of a vector variable ('position.x') in a linear expression.
GN180 | a degradation model on a controllable or continuous variable
    'degrades' models an uncontrollable levels variable (a sensor's health).
GN181 | a degradation step that does not lower the level
    Each step of a degradation model goes from a level to a lower one.
GN182 | a malformed threshold model
    A threshold model has a clock, a rate interval and steps whose thresholds are constants or
    parameters, in the order of the levels.
GN183 | two degradation models of one variable
    A variable degrades in one way: keep one model.
GN190 | an inject with more than one argument
    'inject NAME = sensor_mode(SEVERITY) at T' takes at most one argument, the severity.
GN201 | inconsistent temporal constraints
    The durations and timing constraints admit no schedule (a negative cycle in the simple temporal
    network); the notes show the constraints of the cycle.
GN202 | time points not uniquely ordered
    The paper's unique-ordering restriction: two time points whose order the constraints leave
    open.  Order them with a sequence or a timing constraint.
GN203 | an achieve goal the temporal constraints leave no time
    The constraints merge the goal's start and end into one time point (e.g. 'timing end(A) ->
    start(A) in [0, 5]'), but an achieve goal must drive its variable to its target.  The verified
    model would go to Safing at once and the executive could not drive; check the goal's timings.
GN210 | splitability: a tactic splits an unsplitable achieve goal
    An achieve goal on a controllable variable ends on completion, so no tactic on a controllable
    variable may introduce a time point strictly inside it.  Make it a maintain goal or move the
    sequence out of its interval.
GN220 | level mergeability: concurrent goals with no common level
    Goals on one levels variable that can be active together allow no common level.
GN221 | continuous mergeability: concurrent goals with no common value
    Goals on one continuous variable that can be active together (regions, targets with their
    tolerances) have no common point.
GN222 | continuous mergeability: the solver cannot decide
    The numbers are beyond what the numerical solver handles (a site at 1e30?); use a smaller scale.
GN301 | lowering: a degradation step that is never taken
    A degradation chain starts at the variable's initial level; a step from a higher level is
    unreachable.
GN302 | lowering: a condition the lowering cannot express yet
    The hybrid-automaton lowering cannot express this condition (a guard on a continuous variable,
    the negation of an equality in an unsafe set); the check refuses rather than drop it.
GN303 | lowering: a state variable without the initial value the lowering needs
    Give the variable an 'initially' value.
GN304 | lowering: too many configurations
    The goal network has more configurations than the lowering builds; split the mission.
GN305 | a construct the model cannot represent faithfully
    The lowering (and the executive, which flies what is verified) refuses a construct whose model
    would differ from its flight: different concurrent targets of one variable, a timing constraint
    inside a tactic, a region using '!=' ...
GN306 | lowering: an empty initial region
    The thresholds of a degradation model cannot be ordered with the parameter ranges given, so no
    run starts and every verdict would be vacuous.
GN310 | the PHAVer target cannot express this model
    The PHAVer translation does not cover a feature of the model; use the hytech target.
GN901 | cannot read a file, or a bad command-line value
    The file is missing, a directory, a device, or unreadable; or an option's value is not valid
    (a zero or negative bound, several files without --static).
GN902 | a file that is not UTF-8 text
    Sources are UTF-8 (a leading byte-order mark is accepted).
GN903 | cannot write an output
    The destination is a directory, in a missing folder, the input file or a module it uses, or not
    writable.  Nothing was written.
GN910 | a missing or broken third-party package
    The command needs an optional package that is not installed or does not import; the help names
    the extra to install (pip install 'gnc[extra]'), or the reinstall.
HY001 | syntax error in a HyTech model
    An unexpected token; the help lists what would fit.
HY002 | an unexpected character in a HyTech model
    A character that starts no HyTech token.
HY003 | unexpected end of a HyTech model
    The model ends inside a declaration or the analysis section.
HY004 | a HyTech model nested too deeply
    Expressions nest at most 5000 levels (a sum of N terms is N levels).
HY005 | a number beyond the limits in a HyTech model
    The same limits as GN006: at most 1000 digits, an exponent between -1000 and 1000.
HY010 | '==' in a HyTech model
    HyTech writes '=', not '=='.
HY101 | undeclared variable
    Every variable (and 'dX' rate) of a HyTech model is declared in a 'var' section.
HY102 | unknown location
    A location named in a region, a transition or an 'initially' clause is not a location of that
    automaton.
HY103 | a label missing from the synclabs
    A transition's label must be declared in its automaton's 'synclabs'.
HY104 | a nonlinear term
    Products of variables and division by a variable are not linear.
HY105 | declared twice
    A variable, automaton or location is declared twice, or an automaton has two 'initially'
    clauses.
HY106 | a rate fixed by the variable's kind
    Clocks have rate 1, discrete variables and parameters rate 0: a location cannot give them
    another.
HY107 | a parameter assigned
    Parameters are constant: no jump may assign them.
HY108 | unknown automaton
    A region names an automaton that is not declared.
HY109 | a variable used as a rate, or a region used as a number
    Rates are written 'dX'; region variables hold regions, not numbers.
HY110 | a region variable unknown or used before it is assigned
    Assign a region variable ('init := ...') before using it.
HY111 | no reachability question
    The analysis section must test a reach set against a region (HyTech's 'reach forward from init
    endreach & bad'): without it there is nothing to check.
HY112 | an unsupported HyTech construct
    gnc reads linear hybrid automata: constant rate bounds, no urgent ('asap') transitions.
HY113 | division by zero in a HyTech model
    A constant expression divides by zero.
HY114 | an automaton without an 'initially' clause
    Every automaton states its initial location.
HY115 | a variable assigned twice on one jump
    A jump's updates assign each variable at most once.
HY116 | an unsupported update
    gnc reads updates of the form x' = linear expression.
HY117 | questions from different initial regions
    gnc checks one reachability question; questions from the same initial region are united.
HY118 | an unknown variable kind
    Kinds are analog, clock, discrete, parameter, stopwatch and integrator.
HY119 | not a conjunction of linear constraints
    Guards, invariants and rate constraints are conjunctions ('&') of linear constraints.
HY201 | a blocked label
    At a reached state an automaton offers a label whose guard can hold, but another automaton that
    declares the label does not offer it there, so the transition cannot be taken: 'safe' may hold
    only because the runs are blocked.
HY202 | a time-lock
    A reachable state where time cannot pass (or only boundedly) and no transition can be taken:
    runs stop there.  Found per symbolic state by the vacuity probe, and for every reachable state
    by the time-lock check (the over-approximation's hulls, confirmed on exact states), which also
    names a stuck valuation and the parameters for which it happens.  On a goal network the verdict
    is then inconclusive, never a vacuous safe.
HY203 | a vacuously unreachable unsafe region
    The unsafe region is unreachable, but becomes reachable when every listener offers every label
    it declares: it is unreachable only because labels are blocked.
HY204 | a possible time-lock
    Time-lock freedom is not established: the over-approximation has states where time cannot pass
    and no transition can be taken (or where the dwell has a supremum a strict invariant never
    lets it reach), and the exact search could neither confirm nor refute that they are reachable
    within its bounds; or the check could not run to its end.  On a goal network the verdict is
    then inconclusive; raise --max-states or --timeout, or remove the stuck states (a leg that can
    stop where no exit is enabled, a bound that conflicts with the drive).
HY210 | an empty initial region
    No run starts (no initial disjunct, or constraints that contradict each other), so nothing is
    verified: an error, never a safe.
HY211 | every initial state violates its invariant
    No run starts, so nothing is verified: make the initial region satisfy the initial locations'
    invariants.
HY212 | a trivial question
    The model has no unsafe region, or the goal network has no goals: 'safe' holds trivially.
RT001 | a malformed fault injection
    Write SENSOR_MODE[(SEVERITY)]@t=SECONDS, e.g. gps_fail@t=40 or ladar_drift(0.02)@t=10.
RT002 | an unknown fault mode
    The mode is not one of the runtime's fault modes (the help lists them).
RT003 | a bad injection time
    The time of an injection is a finite number of seconds >= 0.
RT004 | an unknown sensor in an injection
    The injection names a sensor the mission does not fly.
RT005 | a bad route
    A route needs at least two known sites.
RT006 | a derived-health rule reads a sensor nobody provides
    The rule of the derived health reads a health no sensor of the flight provides.
RT007 | a bad severity
    The severity of a fault is a number the mode accepts (the message says the range).
RT008 | an injection after the end of the run
    The injection is at or after the end of the run: it never took effect (a warning).
RT010 | a bad sensor or binding option
    The option is not one the sensor or binding has, or its value has the wrong type.
RT011 | a mission the runtime cannot fly
    The runtime flies one rover: the mission needs sensors and exactly one controllable position,
    the initial values of its controllable variables, conditions it can read in flight, and targets
    within the simulated world's reach (2000 m, or actuator units, of the variable's initial value).
RT020 | a bad run or campaign option
    An option of 'gnc run' or 'gnc campaign' is out of range or contradicts another (a negative
    --seed, --times 0, --resume without --out ...).
RT021 | --dask without dask
    Distributed campaigns need the 'dask[distributed]' package.
RT030 | the results folder cannot be used
    --out is a file, not writable, or holds a manifest that is not JSON.
RT031 | the results folder is locked
    Another campaign is writing the folder (it holds the lock).
RT032 | the results folder holds results
    The folder already holds a campaign's results; give --resume to continue it, or another folder.
RT033 | --resume of another campaign
    The folder was made for another mission, gnc version or options (the differences are listed).
RT040 | not a scenario file
    The scenario file cannot be read or is not a gnc-scenario/1 file.
RT041 | no counterexample to write as a scenario
    'check --scenario' writes a scenario only from an unsafe verdict's counterexample.
RT042 | a scenario of another mission
    The scenario was written for another mission: an error for another file, a warning when only the
    contents changed.
RT044 | a speed bound the rover cannot sustain
    The verified model assumes a lower speed bound the built-in rover cannot hold, so the flight's
    leg times may leave the model (in networks whose clocks read leg times): for the whole pose,
    or for one leg whose turn on the spot, acceleration and approach make the rover's typical
    flight of it slower than the model's slowest rover.
RT045 | the flight left the verified speed envelope
    A leg took longer than the verified model allows (a turn on the spot, slip): the verdict does
    not cover that leg of this flight.
"""


def _parse() -> dict[str, Code]:
    codes: dict[str, Code] = {}
    current: list[str] | None = None
    for line in _TABLE.strip("\n").split("\n"):
        if line.startswith("    "):
            current.append(line.strip())
            continue
        code, _, summary = line.partition(" | ")
        current = []
        codes[code] = (summary, current)  # type: ignore[assignment]
    return {c: Code(c, s, " ".join(lines)) for c, (s, lines) in codes.items()}  # type: ignore[misc]


CODES: dict[str, Code] = _parse()


def lookup(code: str) -> Code | None:
    return CODES.get(code.strip().upper())
