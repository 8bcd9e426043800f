"""Sensor health estimation by voting, and the derived (dependent) health of a rule table.

Health levels
-------------
:class:`Health` is the ordered domain ``FAILED < POOR < FAIR < GOOD`` of the paper's health state
variables. Estimated sensor healths only ever decrease ("once a sensor is failed, it is assumed to
always be failed"; a degraded sensor is not trusted again either), which is also what the health
automaton of the paper's Fig. 7 assumes.

Voting (:class:`HealthMonitor`)
-------------------------------
The paper converts each sensor's output "to a measured position and velocity value" and compares it
"to the other sensors' outputs", then votes. Here the conversion is done by the filter bank
(:mod:`gnc.runtime.kalman`): the filter of a set of sensors *is* that set's implied position and
velocity, with its covariance. The evidence is the bank's exponentially weighted mean normalised
innovation squared per degree of freedom, ``q[k, j]`` (expected value 1 when filter ``k`` and
sensor ``j`` agree with their noise models).

For sensor ``s`` every filter ``c`` of other sensors that are all GOOD is a candidate voter. It
votes when it is *internally consistent* (``q[c, o] <= sound_threshold`` for each of its sensors
``o``: the reference itself is sound), and its statistic is

.. math::

    d(c, s) = \\max\\Big(\\max_{o \\in c \\cup \\{s\\}} q[c \\cup \\{s\\}, o],\\;
                        q[c, s]\\ \\text{if } c \\text{ is informative for } s\\Big),

i.e. how much adding ``s`` to a sound reference spoils it, and how far ``s``'s measurements lie from
the reference's prediction. ``c`` is informative for ``s`` when the reference's uncertainty in ``s``'s
measurement space is not much larger than ``s``'s own noise,
``tr(H P_c H^T) <= informative_ratio * tr(R_s)`` (a dead-reckoned position cannot judge a GPS).
A vote is GOOD for ``d <= fair_threshold``, FAIR for ``d <= poor_threshold`` and POOR above. The
candidate level is the median vote (the upper one of an even count: two references that disagree
do not condemn a sensor). A sensor is lowered to level ``L`` once the candidate has been ``<= L``
continuously for ``hold_time`` seconds (hysteresis against single outliers and turn transients).
A sensor whose output has been invalid or missing for ``fail_after`` seconds (or ``fail_periods``
of its own output intervals, if longer) is FAILED.

Blame (fault isolation across filter subsets). A biased or drifting sensor spoils every filter it
is in, so when the others are compared with it they look faulty too (a LADAR drifting at 2 cm/s
drags every filter with it, and the GPS disagrees with all of them). A sensor voted below its
level is therefore lowered only if it is the best explanation: with ``pool`` the suspected and
the GOOD sensors, excluding it must leave the most consistent set, clearly so, on both time
scales. With ``E(s) = max_o q[pool - {s}, o]`` (the internal consistency of the filter without
``s``) on the fast statistic ``q`` (2 s) and ``E_slow(s)`` on the slow one (the bank's
``nis_long``, 10 s), ``s`` is lowered only if ``E(s) + blame_margin <= E(k)`` for every other
``k`` of the pool (the fast evidence singles it out) and ``E_slow(s) <= E_slow(k) + blame_margin``
(the long history does not contradict it). The slow statistic guards against early, ambiguous
evidence: a LADAR drifting at 2 cm/s first disagrees with the odometry (by the drift rate, a
fraction of a standard deviation per sample) before its offset from the GPS is clear, and the
filter of GPS and LADAR still looks consistent; blaming the odometry then would be a guess.
Finally the explanation must be unique: excluding any other sensor of the pool must leave a set
with ``E(k) > isolation_threshold``. A filter that cannot see a fault looks consistent (the filter
of GPS and odometry has no heading sensor and bends its heading to follow a drifting GPS), and two
consistent leave-one-out sets are two explanations. A heading can refute one of them: when a pose
sensor's heading alone disagrees with the filter of the others (the bank's ``heading_long`` above
``heading_refute``: that filter bent its heading), "this sensor is faulty" is no explanation, and
an accused sensor whose exclusion leaves a consistent set is compared with the rivals left. This
assumes that a fault of a pose sensor's position leaves its heading alone (a LADAR matched to a
translated map). When neither explanation is clearly better, or both are good, the vote lowers
nobody (no blame rather than a wrong one).

Invalid outputs. A sensor flags outputs invalid only when faulty, so the fraction of invalid
outputs (the bank's ``invalid_rate``, time constant 2 s) is direct evidence: at least
``invalid_fair`` is FAIR, at least ``invalid_poor`` POOR (after ``hold_time``), which catches an
intermittent sensor whose valid outputs keep it from being FAILED.

Degradations land in FAIR or POOR by their size: noise ``k`` times the advertised one gives
``q`` of about ``k**2``, so with the default thresholds ``k`` about 2-3.5 reads FAIR and more
reads POOR; a bias adds ``(b / sigma)**2`` per degree of freedom.

Assumptions (what the vote can and cannot tell; see also ``docs/runtime.md``):

* one sensor at a time goes bad (the isolation compares leave-one-out subsets);
* every sensor's advertised ``R`` is calibrated (nominal NIS about 1): the thresholds are in
  units of the advertised noise, so a sensor whose ``R`` is too small raises false alarms and one
  whose ``R`` is too large hides faults;
* faults show in the measurements within the averaging windows: a stuck odometer at constant
  cruise speed is invisible until the speed changes; a bias or drift smaller than a few standard
  deviations of the others' noise is invisible (and stays GOOD);
* with only two sensors observing position, a pure bias of one is indistinguishable from the
  opposite bias of the other (odometry measures speed, not position): the blame rule then lowers
  neither. The paper's degradations add noise, which the motion model exposes; a drift shows as a
  speed the odometry does not confirm.

Derived health (:func:`derived_health`)
----------------------------------------
The mission's dependent state variable is an ordered rule table: the first case whose condition
holds gives the level, else the default. :func:`compile_rule` compiles it from the mission's own
``state ... dependent`` rule; :data:`PAPER_SYSTEM_HEALTH` is the paper's, compiled from its source.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from gnc.runtime.kalman import KIND_STATE_INDICES, FilterBank

__all__ = [
    "PAPER_SYSTEM_HEALTH",
    "AllOf",
    "AnyOf",
    "Compare",
    "Condition",
    "Health",
    "HealthChange",
    "HealthConfig",
    "HealthMonitor",
    "Not",
    "RuleTable",
    "compile_rule",
    "derived_health",
    "paper_system_health",
    "healthy_set",
]


class Health(enum.IntEnum):
    """Ordered health levels: ``FAILED < POOR < FAIR < GOOD``."""

    FAILED = 0
    POOR = 1
    FAIR = 2
    GOOD = 3


# ---------------------------------------------------------------------------- rule tables

_OPS = {
    "==": lambda a, b: a == b,
    "!=": lambda a, b: a != b,
    ">=": lambda a, b: a >= b,
    ">": lambda a, b: a > b,
    "<=": lambda a, b: a <= b,
    "<": lambda a, b: a < b,
}


@dataclass(frozen=True, slots=True)
class Compare:
    """``variable OP level``, e.g. ``Compare("gps", ">=", Health.FAIR)``."""

    variable: str
    op: str
    level: Health

    def __post_init__(self) -> None:
        if self.op not in _OPS:
            raise ValueError(f"Compare.op must be one of {sorted(_OPS)}, got {self.op!r}")
        object.__setattr__(self, "level", Health(self.level))

    def holds(self, healths: Mapping[str, Health]) -> bool:
        try:
            value = healths[self.variable]
        except KeyError:
            raise KeyError(f"rule refers to {self.variable!r}, not among {sorted(healths)}") from None
        return _OPS[self.op](Health(value), self.level)


@dataclass(frozen=True, slots=True)
class AllOf:
    """Conjunction of conditions (true when empty)."""

    terms: tuple[Condition, ...]

    def holds(self, healths: Mapping[str, Health]) -> bool:
        return all(term.holds(healths) for term in self.terms)


@dataclass(frozen=True, slots=True)
class AnyOf:
    """Disjunction of conditions (false when empty)."""

    terms: tuple[Condition, ...]

    def holds(self, healths: Mapping[str, Health]) -> bool:
        return any(term.holds(healths) for term in self.terms)


@dataclass(frozen=True, slots=True)
class Not:
    """Negation of a condition."""

    term: Condition

    def holds(self, healths: Mapping[str, Health]) -> bool:
        return not self.term.holds(healths)


Condition = Compare | AllOf | AnyOf | Not


@dataclass(frozen=True, slots=True)
class RuleTable:
    """An ordered rule: ``cases[i] = (level, condition)``; the first that holds wins, else ``default``."""

    cases: tuple[tuple[Health, Condition], ...]
    default: Health

    def variables(self) -> frozenset[str]:
        """The health variables the rule reads."""
        found: set[str] = set()

        def walk(cond: Condition) -> None:
            if isinstance(cond, Compare):
                found.add(cond.variable)
            elif isinstance(cond, (AllOf, AnyOf)):
                for term in cond.terms:
                    walk(term)
            elif isinstance(cond, Not):
                walk(cond.term)
            else:
                raise TypeError(f"not a condition: {cond!r}")

        for _, cond in self.cases:
            walk(cond)
        return frozenset(found)


def derived_health(rule: RuleTable, healths: Mapping[str, Health]) -> Health:
    """Evaluate a rule table on the current healths: the level of the first case that holds.

    Parameters
    ----------
    rule : RuleTable
        The mission's rule for the dependent variable.
    healths : mapping of str to Health
        Current level of every variable the rule reads.

    Raises
    ------
    KeyError
        When the rule reads a variable missing from ``healths``.
    """
    for level, condition in rule.cases:
        if condition.holds(healths):
            return Health(level)
    return Health(rule.default)


def compile_rule(network, name: str, sensor_of: Mapping[str, str] | None = None) -> RuleTable:
    """The :class:`RuleTable` of the mission's own rule for the dependent variable ``name``.

    ``network`` is a resolved :class:`gnc.ir.goalnet.GoalNetwork`; ``sensor_of`` maps each
    uncontrollable health variable to the sensor whose vote estimates it (default: the variables'
    ``estimated by health_vote(SENSOR)`` bindings).  A level test ``gps_health >= FAIR`` becomes
    ``Compare("gps", ">=", FAIR)``; a test of another dependent variable is inlined through its rule
    (first case that holds).  Raises ``ValueError`` for what a vote cannot read (a continuous
    comparison, ``active``, ``safing``, a variable no sensor estimates, levels outside :class:`Health`).
    """
    from gnc.ir import goalnet as ir  # the runtime's vote does not need the IR unless a rule is compiled

    if sensor_of is None:
        sensor_of = {v.name: v.estimator.args[0] for v in network.states.values()
                     if v.estimator is not None and v.estimator.func == "health_vote" and v.estimator.args}

    def level(text: str) -> Health:
        try:
            return Health[text]
        except KeyError:
            raise ValueError(f"'{text}' is not a health level ({', '.join(h.name for h in Health)})") from None

    def is_of(var: str, allowed) -> Condition:
        if var in sensor_of:
            levels = sorted(level(x) for x in allowed)
            if not levels:
                return AnyOf(())
            if levels == list(range(levels[0], Health.GOOD + 1)):
                return Compare(sensor_of[var], ">=", levels[0]) if levels[0] > Health.FAILED else AllOf(())
            return AnyOf(tuple(Compare(sensor_of[var], "==", x) for x in levels))
        state = network.states[var]
        if not isinstance(state.rule, tuple):
            raise ValueError(f"the rule reads '{var}', which no sensor's health vote estimates")
        # var in allowed  <=>  the first case that holds gives a level in allowed
        out: list[Condition] = []
        before: list[Condition] = []
        for case in state.rule:
            cond = AllOf(()) if case.when is None else convert(case.when)
            if case.level in allowed:
                out.append(AllOf(tuple(Not(b) for b in before) + (cond,)))
            before.append(cond)
            if case.when is None:
                break
        return AnyOf(tuple(out))

    def convert(cond) -> Condition:
        match cond:
            case ir.LevelIn(var=var, allowed=allowed):
                return is_of(var, allowed)
            case ir.AllOf(items=items):
                return AllOf(tuple(convert(i) for i in items))
            case ir.AnyOf(items=items):
                return AnyOf(tuple(convert(i) for i in items))
            case ir.Negation(item=item):
                return Not(convert(item))
            case ir.Always():
                return AllOf(())
        raise ValueError(f"a health rule cannot read {type(cond).__name__} conditions")

    var = network.states[name]
    if not isinstance(var.rule, tuple):
        raise ValueError(f"'{name}' has no rule table")
    cases: list[tuple[Health, Condition]] = []
    default = Health.FAILED
    for case in var.rule:
        if case.when is None:
            default = level(case.level)
            break
        cases.append((level(case.level), convert(case.when)))
    return RuleTable(tuple(cases), default)


#: The paper's system health, as the paper's mission (``examples/two_sites.gn``) writes it.
PAPER_RULE_SOURCE = """use rover
state system_health : dependent Health =
    GOOD if gps_health == GOOD and (ladar_health >= FAIR or odometry_health >= FAIR)
    FAIR if ladar_health >= FAIR and odometry_health >= FAIR
    POOR otherwise
"""


def paper_system_health() -> RuleTable:
    """The paper's rule, compiled from :data:`PAPER_RULE_SOURCE` (GOOD if gps == GOOD and (ladar >= FAIR
    or odometry >= FAIR); FAIR if ladar >= FAIR and odometry >= FAIR; POOR otherwise)."""
    global _PAPER
    if _PAPER is None:
        from gnc.analysis.resolve import resolve
        from gnc.parser.loader import load_text

        _PAPER = compile_rule(resolve(load_text(PAPER_RULE_SOURCE, "<paper rule>")), "system_health")
    return _PAPER


_PAPER: RuleTable | None = None


def __getattr__(name: str):
    if name == "PAPER_SYSTEM_HEALTH":  # compiled on first use, not at import
        return paper_system_health()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def healthy_set(healths: Mapping[str, Health]) -> frozenset[str]:
    """The sensors whose filter the estimate comes from.

    The GOOD sensors; when none is GOOD, the best tier still available (FAIR, then POOR), so that a
    degraded sensor is still preferred to pure dead reckoning; empty when every sensor has FAILED.
    """
    for tier in (Health.GOOD, Health.FAIR, Health.POOR):
        chosen = frozenset(name for name, level in healths.items() if level >= tier)
        if chosen:
            return chosen
    return frozenset()


# ---------------------------------------------------------------------------- voting


@dataclass(frozen=True, slots=True)
class HealthConfig:
    """Thresholds and times of the health vote.

    Attributes
    ----------
    fair_threshold : float
        Mean NIS per degree of freedom above which a vote is at most FAIR (and a reference filter
        is not consistent enough to vote).
    poor_threshold : float
        Mean NIS per degree of freedom above which a vote is POOR.
    sound_threshold : float
        A reference filter votes only while the statistics of its own sensors are all below this
        (stricter than ``fair_threshold``, so that a reference that is itself drifting towards a
        fault does not condemn the sensor it is compared with).
    informative_ratio : float
        A reference filter judges a sensor's raw measurement only when
        ``tr(H P H^T) <= informative_ratio * tr(R)``.
    hold_time : float
        Seconds the candidate level must persist before the health is lowered (s).
    fail_after : float
        Seconds without a valid output after which the sensor is FAILED (s) ...
    fail_periods : float
        ... or this many of the sensor's own output intervals, whichever is longer (a slow sensor
        is not failed for being slow).
    warmup : float
        Seconds from the start before any vote (filters converging from the initial covariance) (s).
    min_samples : int
        Valid measurements a sensor must have produced before it votes or is voted on.
    blame_margin : float
        How much more consistent (slow NIS per degree of freedom) the set without the accused
        sensor must be than the set without any other before the accused is lowered.
    isolation_threshold : float
        The accused is lowered only if excluding any *other* sensor of the pool leaves a set whose
        fast statistic exceeds this: when two leave-one-out sets are consistent, the evidence has
        two explanations (a GPS drift absorbed by the heading of the filter of GPS and odometry
        looks like a LADAR fault) and nobody is blamed.
    heading_refute : float
        A pose sensor's heading testifies against the filter of the pool without it when its slow
        heading-only NIS against that filter (the bank's ``heading_long``) exceeds this: the
        explanation "that pose sensor is the faulty one" is then refuted, which breaks the tie
        between two consistent leave-one-out sets (a GPS drift absorbed by the heading of the
        filter of GPS and odometry, which the LADAR's heading contradicts).
    invalid_fair, invalid_poor : float
        Fractions of invalid outputs at which a sensor is voted FAIR and POOR.
    """

    fair_threshold: float = 4.0
    poor_threshold: float = 16.0
    sound_threshold: float = 2.5
    informative_ratio: float = 10.0
    hold_time: float = 1.0
    fail_after: float = 1.0
    fail_periods: float = 3.0
    warmup: float = 2.0
    min_samples: int = 5
    blame_margin: float = 0.25
    isolation_threshold: float = 1.5
    heading_refute: float = 2.0
    invalid_fair: float = 0.05
    invalid_poor: float = 0.2

    def __post_init__(self) -> None:
        if not 0.0 < self.sound_threshold <= self.fair_threshold < self.poor_threshold:
            raise ValueError("HealthConfig: need 0 < sound_threshold <= fair_threshold < poor_threshold")
        for name in ("hold_time", "fail_after", "fail_periods", "warmup", "informative_ratio"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"HealthConfig.{name} must be >= 0")


@dataclass(frozen=True, slots=True)
class HealthChange:
    """A change of an estimated health (for the event log)."""

    t: float
    sensor: str
    old: Health
    new: Health
    reason: str


class HealthMonitor:
    """Per-sensor health estimators voting on the statistics of a :class:`FilterBank`.

    Parameters
    ----------
    bank : FilterBank
        The bank whose statistics are read (its sensors are the ones estimated).
    config : HealthConfig
        Thresholds and times.
    t0 : float
        Start time (s): validity is counted from here.
    periods : mapping of str to float, optional
        Nominal output period (s) of each sensor, for ``fail_periods``; a sensor without one uses
        the interval between its last two valid outputs (and ``fail_after`` alone before it has two).

    Call :meth:`evaluate` periodically. Everything it needs it reads from the bank: the NIS
    statistics, the covariances, and the time of each sensor's last valid measurement (an invalid
    or non-finite output, or none at all, leaves that clock where it was).
    """

    def __init__(
        self,
        bank: FilterBank,
        config: HealthConfig = HealthConfig(),
        t0: float = 0.0,
        periods: Mapping[str, float] | None = None,
    ) -> None:
        self.bank = bank
        self.config = config
        self.t0 = float(t0)
        n = bank.n_sensors
        self.names = bank.sensor_names
        periods = dict(periods or {})
        unknown = sorted(set(periods) - set(self.names))
        if unknown:
            raise ValueError(f"periods: unknown sensors {unknown}; the bank has {list(self.names)}")
        self._periods = [float(periods.get(name, math.nan)) for name in self.names]
        self._levels = [Health.GOOD] * n
        self._below_since: list[dict[Health, float | None]] = [
            {Health.FAIR: None, Health.POOR: None} for _ in range(n)
        ]
        self.changes: list[HealthChange] = []
        # Every (sensor s, reference c) pair with c a non-empty set of other sensors, flattened so
        # that one vectorised pass evaluates all votes: pair_c | bit(s) is the joint filter.
        pair_s, pair_c = [], []
        for j in range(n):
            for c in range(1, bank.n_rows):
                if not c >> j & 1:
                    pair_s.append(j)
                    pair_c.append(c)
        # (sensor, reference, joint filter, the state components the sensor observes) of every
        # pair, in plain ints: at 9-90 pairs a Python loop costs less than numpy's per-call overhead
        self._pairs = tuple((j, c, c | (1 << j), KIND_STATE_INDICES[bank.sensor_kinds[j]])
                            for j, c in zip(pair_s, pair_c))

    @property
    def levels(self) -> dict[str, Health]:
        """Current health of every sensor."""
        return dict(zip(self.names, self._levels))

    def _set(self, j: int, level: Health, t: float, reason: str) -> None:
        old = self._levels[j]
        if level < old:
            self._levels[j] = level
            self.changes.append(HealthChange(t, self.names[j], old, level, reason))

    def _own(self, stats: np.ndarray | None = None) -> np.ndarray:
        """Worst statistic of each filter's own sensors: its internal consistency, shape (rows,)."""
        q = self.bank.nis_mean if stats is None else stats
        return np.maximum.reduce(np.where(self.bank.member, q, 0.0), axis=1)

    def votes(self, own: np.ndarray | None = None) -> list[list[Health]]:
        """The current votes of the reference filters on each sensor (an empty list: none can vote).

        For sensor ``s`` and a reference filter ``c`` of other GOOD sensors (with their minimum
        samples) that is sound (``own[c] <= sound_threshold``): ``d = max(own[c | s], q[c, s])``
        when ``c`` predicts ``s``'s components informatively (``tr(H P_c H^T) <= informative_ratio
        tr(R_s)``), else ``own[c | s]``; the vote is GOOD up to ``fair_threshold``, FAIR up to
        ``poor_threshold``, POOR above.
        """
        cfg = self.config
        bank = self.bank
        q = bank.nis_mean.tolist()
        own = (self._own() if own is None else own).tolist()
        good_mask = 0
        for o, level in enumerate(self._levels):
            if level == Health.GOOD and bank.nis_count[o] >= cfg.min_samples:
                good_mask |= 1 << o
        sound, ratio, fair, poor = cfg.sound_threshold, cfg.informative_ratio, cfg.fair_threshold, cfg.poor_threshold
        diag = bank.P.diagonal(axis1=1, axis2=2).tolist()
        trace_R = [bank.last_trace_R(j) for j in range(bank.n_sensors)]
        out: list[list[Health]] = [[] for _ in range(bank.n_sensors)]
        for j, c, joint, comps in self._pairs:
            if c & ~good_mask or not own[c] <= sound:
                continue
            row = diag[c]
            tr = 0.0
            for i in comps:
                tr += row[i]
            d = max(own[joint], q[c][j]) if tr <= ratio * trace_R[j] else own[joint]
            out[j].append(Health.GOOD if d <= fair else Health.FAIR if d <= poor else Health.POOR)
        return out

    def evaluate(self, t: float) -> dict[str, Health]:
        """Vote on every sensor at time ``t`` (s) and return the (never increasing) healths."""
        cfg = self.config
        t = float(t)
        bank = self.bank
        own = self._own()
        all_votes = self.votes(own) if t - self.t0 >= cfg.warmup else None
        candidates: dict[int, Health] = {}
        for j in range(bank.n_sensors):
            if self._levels[j] == Health.FAILED:
                continue
            last_valid = max(self.t0, bank.last_measurement_time(j))
            interval = self._periods[j]
            if math.isnan(interval):
                interval = bank.last_interval(j)
            limit = cfg.fail_after if math.isnan(interval) else max(cfg.fail_after, cfg.fail_periods * interval)
            if t - last_valid >= limit:
                self._set(j, Health.FAILED, t, f"no valid output for {t - last_valid:.2f} s")
                continue
            if all_votes is None or bank.nis_count[j] < cfg.min_samples:
                continue
            votes = all_votes[j]
            if not votes:
                # No sound reference: no evidence either way, and a pending downgrade lapses.
                candidates[j] = self._levels[j]
                continue
            ranked = sorted(votes, reverse=True)
            candidates[j] = ranked[(len(ranked) - 1) // 2]

        # Blame: a sensor voted below its level is lowered only if excluding it leaves the most
        # consistent set, among the sets left by excluding any one of the sensors under suspicion
        # or still GOOD. A biased sensor spoils every filter it is in, so in comparisons with it the
        # others look faulty too; excluding the culprit, and only the culprit, makes the rest agree.
        accused = [j for j, c in candidates.items() if c < self._levels[j]]
        tie_broken: set[int] = set()
        if accused:
            pool = set(accused) | {o for o, level in enumerate(self._levels) if level == Health.GOOD}
            base = sum(1 << o for o in pool)
            slow = self._own(bank.nis_long)

            def excluded(stats: np.ndarray) -> dict[int, float]:
                return {k: float(stats[base & ~(1 << k)]) if base & ~(1 << k) else math.inf for k in pool}

            fast_e, slow_e = excluded(own), excluded(slow)
            # explanations refuted by a heading: pose sensor k's heading contradicts the filter of
            # the others (that filter bent its heading to follow a faulty position sensor)
            refuted = {k for k in pool if bank.sensor_kinds[k] == "pose" and base & ~(1 << k)
                       and bank.heading_long[base & ~(1 << k), k] > cfg.heading_refute}
            #: The last blame comparison ``(t, fast E, slow E, accused, refuted)`` (diagnostics).
            self.last_spoil = (t, fast_e, slow_e, list(accused), sorted(refuted))
            for j in accused:
                rivals = [k for k in fast_e if k != j]
                if refuted and fast_e[j] <= cfg.isolation_threshold and slow_e[j] <= cfg.isolation_threshold:
                    # excluding j leaves a consistent set: a heading's testimony may break the tie
                    # with another consistent explanation (not the accused's own heading, and
                    # never down to no rival at all)
                    kept = [k for k in rivals if k not in refuted]
                    if kept and len(kept) < len(rivals):
                        rivals = kept
                        tie_broken.add(j)
                fast_o = [fast_e[k] for k in rivals]
                slow_o = [slow_e[k] for k in rivals]
                clearly_best = not fast_o or fast_e[j] + cfg.blame_margin <= min(fast_o)
                not_refuted = not slow_o or slow_e[j] <= min(slow_o) + cfg.blame_margin
                # a second explanation: excluding another sensor leaves a consistent set too
                unique = not fast_o or min(fast_o) > cfg.isolation_threshold
                if not (clearly_best and not_refuted and unique):
                    candidates[j] = self._levels[j]
        # outputs flagged invalid: direct evidence, needing no reference
        invalid: dict[int, float] = {}
        if all_votes is not None:
            for j in range(bank.n_sensors):
                if self._levels[j] == Health.FAILED or j not in candidates and bank.nis_count[j] < cfg.min_samples:
                    continue
                rate = bank.invalid_rate[j]
                level = Health.POOR if rate >= cfg.invalid_poor else Health.FAIR if rate >= cfg.invalid_fair else None
                if level is not None:
                    candidates[j] = min(candidates.get(j, self._levels[j]), level)
                    invalid[j] = rate

        for j, candidate in candidates.items():
            below = self._below_since[j]
            for level in (Health.FAIR, Health.POOR):
                if candidate <= level:
                    if below[level] is None:
                        below[level] = t
                else:
                    below[level] = None
            for level in (Health.POOR, Health.FAIR):
                since = below[level]
                if since is not None and t - since >= cfg.hold_time:
                    why = (f"{invalid[j]:.0%} of its outputs invalid" if j in invalid
                           else f"voted {level.name} by {len(all_votes[j])} reference filter(s)")
                    if j in tie_broken and j not in invalid:
                        why += " (a heading refutes the other explanation)"
                    self._set(j, level, t, why)
                    break
        return self.levels
