"""The one engine policy of ``gnc check``, for goal networks (``.gn``) and HyTech models (``.hy``) alike.

Both check paths build a :class:`Budget` from the command line (:func:`budget_from_args`, which
refuses meaningless bounds as usage errors) and ask :func:`decide` for the answer; nothing else
chooses an engine.  The policy only uses the engines' public entry points
(:func:`gnc.backends.reach.paths.check`, :func:`gnc.backends.reach.fixpoint.check`).

``--engine``
    ``paths``, ``fixpoint``: that engine alone.  ``both``: the two, each on the whole budget; the
    answer carries both engines' figures and whether they agree (a disagreement is an internal
    error: verdict ``engines-disagree``, exit 70).  ``auto`` (the default), measured on the
    benchmark set by ``bench/bench_engine_policy.py``: the fixpoint engine first -- it is the
    faster or the only conclusive engine on every model with a cycle, on every lowered goal
    network and on the generated families -- then, if it stopped on a bound, the path engine: on
    an acyclic model with what is left of the budget (it may still decide what the fixpoint could
    not), on a cyclic one (where it can only find a counterexample) for as long as the fixpoint ran.
``--timeout T``
    bounds the *whole command* -- reading, lowering, every engine, the counterexample, the
    parameter region and the vacuity probe -- to ``T`` seconds plus a small grace: the engines get
    what is left of the budget when they start, and a hard alarm (:func:`hard_deadline`) stops
    whatever is still running at ``T + GRACE`` with *inconclusive*.
``--max-states N``
    the symbolic-state bound of each engine run (path prefixes or polyhedra), then *inconclusive*.

A *safe* answer is never returned for a model whose initial region is empty or violates its
invariant (:func:`gnc.backends.reach.guards.initial_problems`: an error, nothing was verified); a
model without an unsafe region gets a warning.
"""

from __future__ import annotations

import math
import signal
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

from gnc.diagnostics import Diagnostic, GncError

ENGINES = ("auto", "paths", "fixpoint", "both")
DEFAULT_MAX_STATES = 100_000
#: what ``--timeout T`` may overrun by (the issue's contract is ``T + 0.5 s``); the hard alarm
#: fires at ``T + ALARM`` and the answer is printed by ``T + GRACE``
GRACE = 0.5
ALARM = 0.3
#: the vacuity probe after a fixpoint answer is a short look, not a second verification
PROBE_SECONDS = 0.5
PROBE_STATES = 60
#: the time-lock check after a *safe* answer (hulls, then an exact confirmation of candidates),
#: under ``--timeout`` (at most this, and half of what is left); without it only state bounds apply
TIMELOCK_SECONDS = 2.0
#: ``--engine both`` without ``--timeout``: the path engine's time on a cyclic model (at least)
BOTH_CYCLIC_SECONDS = 5.0


@dataclass(frozen=True, slots=True)
class Budget:
    """The bounds of one ``gnc check`` command."""

    max_states: int = DEFAULT_MAX_STATES
    timeout: float | None = None  #: seconds for the whole command (``None``: unbounded)
    start: float = field(default_factory=time.monotonic)  #: when the command started (monotonic)
    #: complete the unsafe parameter region up to ``max_states`` (no budget after the first witness)
    complete_region: bool = False

    @property
    def deadline(self) -> float | None:
        return None if self.timeout is None else self.start + self.timeout

    def remaining(self) -> float | None:
        """Seconds left (at least 1 ms, so an engine still returns *inconclusive* by itself)."""
        if self.timeout is None:
            return None
        return max(self.deadline - time.monotonic(), 1e-3)

    def expired(self) -> bool:
        return self.timeout is not None and time.monotonic() >= self.deadline


def usage_error(message: str, hint: str | None = None) -> GncError:
    return GncError(Diagnostic("GN901", message, help=hint))


def budget_from_args(args, start: float | None = None) -> Budget:
    """The validated bounds of ``gnc check`` (``GN901``, exit 2, for meaningless values)."""
    max_states = getattr(args, "max_states", DEFAULT_MAX_STATES)
    timeout = getattr(args, "timeout", None)
    engine = getattr(args, "engine", "auto") or "auto"
    if engine not in ENGINES:
        raise usage_error(f"--engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if max_states is None:
        max_states = DEFAULT_MAX_STATES
    if isinstance(max_states, bool) or not isinstance(max_states, int) or max_states < 1:
        raise usage_error(f"--max-states must be a whole number of at least 1, got {max_states!r}")
    if timeout is not None:
        if not isinstance(timeout, (int, float)) or math.isnan(timeout) or timeout <= 0:
            raise usage_error(f"--timeout must be a positive number of seconds, got {timeout!r}")
        if math.isinf(timeout):
            raise usage_error("--timeout must be finite", "leave --timeout out for no time limit")
    return Budget(max_states, None if timeout is None else float(timeout),
                  time.monotonic() if start is None else start, bool(getattr(args, "complete_region", False)))


# ---------------------------------------------------------------------------------------------
# The hard deadline: whatever runs (a parser, the lowering, an engine) stops at T + ALARM.


class OutOfTime(BaseException):
    """Raised by the alarm at the hard deadline (a BaseException: no ``except Exception`` eats it)."""


class Overtime(BaseException):
    """Raised by the alarm when a :func:`time_box` runs out (before the hard deadline)."""


#: Seconds after which an alarm whose exception was dropped rings again.
RING_AGAIN = 0.05


class _Alarm:
    hard_at: float | None = None  #: monotonic time of the hard deadline's alarm, while one is set
    box_at: float | None = None  #: monotonic time of the innermost time box's alarm


def _ring(signum, frame):
    if _importing(frame):
        # never interrupt an import: it would leave a half-initialised module in sys.modules
        # (numpy, scipy, ppl are imported lazily): ring again as soon as it is done
        signal.setitimer(signal.ITIMER_REAL, 0.01)
        return
    # An exception raised where Python cannot propagate it -- inside a garbage-collector callback,
    # a __del__ or a weakref callback -- is reported as "unraisable" and dropped, and the deadline
    # with it (seen: a gc callback of hypothesis').  So ring again shortly, until the deadline's (or
    # the box's) ``finally`` disarms the timer; both catch sites are outside their context.
    signal.setitimer(signal.ITIMER_REAL, RING_AGAIN)
    if _Alarm.box_at is not None and (_Alarm.hard_at is None or _Alarm.box_at < _Alarm.hard_at):
        raise Overtime()
    raise OutOfTime()


def _importing(frame) -> bool:
    while frame is not None:
        if frame.f_code.co_filename.startswith("<frozen importlib"):
            return True
        frame = frame.f_back
    return False


def _arm(at: float | None) -> None:
    signal.setitimer(signal.ITIMER_REAL, 0 if at is None else max(at - time.monotonic(), 1e-3))


@contextmanager
def hard_deadline(budget: Budget):
    """Raise :class:`OutOfTime` in the main thread at ``budget.deadline + ALARM`` (Unix, main thread)."""
    if budget.timeout is None or not hasattr(signal, "setitimer"):
        yield
        return
    try:
        previous = signal.signal(signal.SIGALRM, _ring)
    except ValueError:  # not the main thread: the engines' own deadlines still hold
        yield
        return
    _Alarm.hard_at, _Alarm.box_at = budget.deadline + ALARM, None
    _arm(_Alarm.hard_at)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        _Alarm.hard_at = _Alarm.box_at = None
        signal.signal(signal.SIGALRM, previous)


@contextmanager
def time_box(seconds: float):
    """Raise :class:`Overtime` inside after ``seconds`` (for work whose result is optional: the
    vacuity probe); the hard deadline, if earlier, still raises :class:`OutOfTime`."""
    if not hasattr(signal, "setitimer") or _Alarm.box_at is not None:
        yield
        return
    own_handler = _Alarm.hard_at is None
    if own_handler:
        try:
            previous = signal.signal(signal.SIGALRM, _ring)
        except ValueError:
            yield
            return
    _Alarm.box_at = time.monotonic() + seconds
    _arm(min(_Alarm.box_at, _Alarm.hard_at or math.inf))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        _Alarm.box_at = None
        if own_handler:
            signal.signal(signal.SIGALRM, previous)
        else:
            _arm(_Alarm.hard_at)


def out_of_time_result(budget: Budget, what: str):
    """The answer when the hard deadline stopped ``what`` (e.g. "reading the model")."""
    from gnc.backends.reach.result import CheckResult, Stats

    return CheckResult("inconclusive", stats=Stats(seconds=time.monotonic() - budget.start, engine="none"),
                       reason=f"timeout after {budget.timeout:g} s ({what} did not finish)")


# ---------------------------------------------------------------------------------------------
# The engines and the policy.


def fixpoint_module():
    """The fixpoint engine, or ``GN910`` when pplpy is missing or broken."""
    from gnc.optional import require

    module = require("gnc.backends.reach.fixpoint", "the fixpoint engine")
    if not module.available():  # pplpy missing or broken: name it
        require("ppl", "the fixpoint engine")
    return module


def run_paths(system, budget: Budget, max_states: int | None = None):
    from gnc.backends.reach import paths

    limits = paths.Limits(max_states=max_states or budget.max_states, timeout=budget.remaining())
    # the vacuity warnings come from the same probe as the fixpoint engine's (one policy, and
    # bounded: the engine's own pass does not keep to the time limit on large unsafe sets)
    return _with_path_warnings(system, paths.check(system, limits, vacuity=False), budget)


def run_fixpoint(system, budget: Budget):
    module = fixpoint_module()
    result = module.check(system, max_states=budget.max_states, timeout=budget.remaining(),
                          region_budget=not budget.complete_region)
    return _with_path_warnings(system, result, budget)


def decide(system, engine: str, budget: Budget):
    """The answer of ``gnc check`` for ``system`` with ``--engine engine`` (see the module doc)."""
    from gnc.backends.reach.guards import initial_problems, question_warnings

    problems = initial_problems(system)
    if problems:
        raise GncError(problems)
    if engine == "paths":
        result = run_paths(system, budget)
    elif engine == "fixpoint":
        result = run_fixpoint(system, budget)
    elif engine == "both":
        result = run_both(system, budget)
    else:
        result = run_auto(system, budget)
    extra = tuple(w for w in question_warnings(system) if w not in result.warnings)
    return consistent(replace(result, warnings=extra + result.warnings))


def run_auto(system, budget: Budget):
    from gnc.backends.reach.product import is_cyclic

    fixpoint_module()  # a missing pplpy is a diagnostic, not a silent path-only answer
    t0 = time.monotonic()
    first = run_fixpoint(system, budget)
    if first.verdict != "inconclusive" or budget.expired():
        return first
    fallback = budget
    if is_cyclic(system):
        # on a cycle the path engine can only find a counterexample, never prove: give it as much
        # time as the fixpoint had, not the whole rest (gas_burner.hy: 1 s, not the full timeout)
        spent = time.monotonic() - t0
        left = budget.remaining()
        share = spent if left is None else min(spent, left)
        fallback = Budget(budget.max_states, max(share, 1e-3), time.monotonic())
    second = run_paths(system, fallback)
    if second.verdict != "inconclusive":
        return replace(second, warnings=_merge(second.warnings, first.warnings))
    return first


def run_both(system, budget: Budget):
    """Both engines; the answer says what each found and whether they agree.

    The fixpoint engine runs first, the path engine on what is left of the budget.  Without a
    ``--timeout`` the path engine on a cyclic model (where it can never prove safety, nor complete a
    parameter region) gets ``BOTH_CYCLIC_SECONDS`` or three times the fixpoint's time, the longer.
    """
    from gnc.backends.reach.product import is_cyclic
    from gnc.backends.reach.result import EngineRun

    fixpoint_module()
    t0 = time.monotonic()
    b = run_fixpoint(system, budget)
    path_budget = budget
    if budget.timeout is None and is_cyclic(system):
        path_budget = Budget(budget.max_states, max(BOTH_CYCLIC_SECONDS, 3 * (time.monotonic() - t0)))
    a = run_paths(system, path_budget)
    runs = (EngineRun.of(a), EngineRun.of(b))
    conclusive = {r.verdict for r in (a, b)} - {"inconclusive"}
    if len(conclusive) > 1:
        return replace(a, verdict="engines-disagree", counterexample=a.counterexample or b.counterexample,
                       unsafe_parameters=None, unsafe_parameters_complete=False,
                       reason=f"the engines disagree: paths says {a.verdict}, fixpoint says {b.verdict}",
                       engines=runs, agree=False, warnings=_merge(a.warnings, b.warnings))
    best = b if b.verdict != "inconclusive" else a
    if best.verdict == "unsafe" and a.verdict == b.verdict == "unsafe":
        # the region of the engine that completed it (the fixpoint's when both did: exact projection)
        if a.unsafe_parameters_complete and not b.unsafe_parameters_complete:
            best = a
    # True: the same conclusive verdict; None: at most one engine answered (the other stopped on a bound)
    agree = True if len(conclusive) == 1 and a.verdict == b.verdict else None
    return replace(best, engines=runs, agree=agree, warnings=_merge(b.warnings, a.warnings))


def _merge(first, second):
    return tuple(first) + tuple(w for w in second if w not in first)


def _with_path_warnings(system, result, budget: Budget):
    """Vacuity warnings from a short bounded path exploration, for an answer of the fixpoint engine."""
    from gnc.backends.reach.paths import Limits
    from gnc.backends.reach.probe import explore
    from gnc.backends.reach.vacuity import vacuity_warnings

    if result.verdict != "safe":
        # the warnings explain a *safe* that may hold for a trivial reason; an unsafe answer has
        # its counterexample, an inconclusive one claims nothing (and the probe costs path LPs)
        return result
    # it explores twice (the model, then the model with every label offered): a third of what is left each
    seconds = PROBE_SECONDS if budget.timeout is None else min(PROBE_SECONDS, budget.remaining() / 3)
    small = Limits(max_states=min(budget.max_states, PROBE_STATES), timeout=seconds)
    try:
        if seconds <= 2e-3:
            raise Overtime()
        with time_box(3 * seconds + 0.05):
            outcome = explore(system, small, watch_blocking=True, hits=False)  # safe: no hit to find
            unreached = set(range(len(system.unsafe.disjuncts)))
            warnings = vacuity_warnings(system, None, outcome, small, unreached)
    except Overtime:  # the probe overran its bound: the answer stands, without its warnings
        warnings = []
    return replace(result, warnings=_merge(result.warnings, tuple(warnings) + _timelock_warnings(system, budget,
                                                                                              warnings)))


def _timelock_warnings(system, budget: Budget, probed) -> tuple:
    """HY202/HY204 from the time-lock check of the whole reachable set (:mod:`.timelock`), for a
    *safe* answer: the probe's time-locks are per symbolic state of a bounded exploration; this
    one proves that no reachable state is stuck, or names where one is."""
    from gnc.backends.reach.timelock import TimelockOutcome, after_safe
    from gnc.backends.reach.vacuity import timelock_warnings

    reported = {w.message.split(":")[0] for w in probed if w.code == "HY202"}
    if budget.timeout is None:
        # bounded by states only (phase 1's --max-states, the confirmation's CONFIRM_STATES): a
        # verdict that HY204 can turn inconclusive must not depend on how loaded the machine is
        return tuple(timelock_warnings(system, after_safe(system, budget.max_states, None), reported))
    seconds = min(TIMELOCK_SECONDS, budget.remaining() / 2)
    try:
        with time_box(seconds + 0.05):
            outcome = after_safe(system, budget.max_states, seconds)
    except Overtime:
        outcome = TimelockOutcome(False, reason=f"the check did not finish within {seconds:g} s")
    return tuple(timelock_warnings(system, outcome, reported))


def consistent(result):
    """The answer, made to never contradict itself (see ``docs/cli.md``, *gnc check*).

    * *inconclusive* carries no parameter region (what was found is not a region of anything);
    * *unsafe* never has an empty parameter region that claims to be complete (``none``): the
      counterexample's parameters are unsafe, so an empty region can only be one cut short.
    """
    if result.verdict in ("inconclusive", "engines-disagree"):
        return replace(result, unsafe_parameters=None, unsafe_parameters_complete=False)
    if result.verdict == "unsafe" and result.unsafe_parameters is not None and not result.unsafe_parameters:
        return replace(result, unsafe_parameters_complete=False)
    if result.verdict == "safe" and result.unsafe_parameters is not None:
        return replace(result, unsafe_parameters=(), unsafe_parameters_complete=True)
    return result
