"""Counterexamples flown: fault scenarios from the checker's unsafe verdicts (``--scenario``).

``gnc check MISSION.gn --scenario FILE`` writes, for an unsafe verdict, a *scenario*: the
counterexample restated as what the simulation can do — which state variable degrades, from
which level to which, in which location of the goal automaton and how far into it (model time),
the parameter values, the unsafe region the run reaches, and the sensor faults that make the
runtime's estimated levels degrade the same way.  ``gnc run MISSION.gn --scenario FILE`` flies
it and says whether the simulation reaches the same unsafe region, and if not, why.

From the counterexample to faults
---------------------------------
The model's degrading variables are the mission's health variables.  A sensor's health
(``gps_health``, estimated by the vote on ``gps``) degrades when that sensor is faulted:
``fail`` for its lowest levels, ``degrade`` for the others.  A *dependent* variable
(``system_health``) degrades through its rule: the scenario fails the smallest set of sensors
(extending the set chosen for the variable's previous degradation) under which the rule gives the
target level — :class:`gnc.lowering.elaboration.Semantics` evaluates the rule exactly as the
executive does.

From model time to simulated time
---------------------------------
The model's time is not the simulation's: the model lets the rover drive at any speed of the
mission's speed interval and lets health degrade at any moment allowed by the parameters, while
the simulated rover drives at its controller's speed and the executive sees a fault only when
the health vote detects it.  So the scenario keeps the counterexample's *discrete path*: each
degradation is placed in the same run of the same goal location, at the same relative position
(``fraction`` of the location's dwell), pulled inside by 10 % of the location's simulated dwell
when the counterexample puts it on the location's boundary (a boundary cannot be hit through a
detection latency).  :func:`resolve` measures where the locations are in a nominal flight, and
the detection latency of each fault in a calibration flight, and injects each fault that much
earlier.

Why a flight may not reach the region
-------------------------------------
* **the model's nondeterminism**: the model allows a timing (a degradation at a precise instant,
  a slow drive) that the simulated rover and its health vote do not produce; the report says when
  the fault was detected and where the executive was then;
* **a bound the runtime never reaches**: a timed goal's timeout that the model reaches only by
  driving slower than the rover does (the report gives the simulated dwell against the bound);
* **no fault gives the level**: no set of sensor failures makes the rule give the level.

Scenario file (JSON, ``"format": "gnc-scenario/1"``): ``mission`` (file name, sha256), ``verdict``,
``region`` (``index``, ``reason``, ``locations``: automaton -> location), ``parameters``,
``path`` (the counterexample's steps: ``locations``, ``t`` (model entry time), ``dwell``),
``degradations`` (``variable``, ``from``, ``to``, ``t``, ``location``, ``run``, ``offset``,
``dwell``, ``fraction``, ``faults``: ``[{"sensor", "mode"}]``), ``timed_goals`` (goal ->
``[lb, ub]``), ``timings`` (the timing constraints: ``from``, ``to`` time points such as
``start(A)``, ``bounds``), ``notes``.

Diagnostics: ``RT040`` the scenario file cannot be read or is not a scenario, ``RT041`` the
verdict has no counterexample (safe or inconclusive: nothing to fly), ``RT042`` the scenario
was written for another mission (a warning when the file name matches but not the contents).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path

from gnc.diagnostics import Diagnostic, GncError
from gnc.output import write_atomic

__all__ = ["FORMAT", "Flown", "fly_scenario", "load_scenario", "make_scenario", "reached_at", "resolve",
           "sample_cases", "write_scenario"]

FORMAT = "gnc-scenario/1"
GOALS = "goals"
SAFING = "Safing"


def _num(text) -> float:
    return float(Fraction(str(text)))


def _err(code: str, message: str, help: str | None = None) -> GncError:
    return GncError(Diagnostic(code, message, help=help))


# ---------------------------------------------------------------------------- writing (gnc check)


def make_scenario(report, result_json: dict, region_index: int | None, unsafe_reasons, file: str,
                  unsafe_locations: Sequence[dict] | None = None) -> dict:
    """The scenario of a checker answer (``CheckResult.to_json()``), or raise ``RT041``.

    ``unsafe_locations`` (per unsafe disjunct, the locations it names) lets a flight reach the
    region through any disjunct of the same unsafe set (``odometry_health <= POOR`` is one disjunct
    per level; the counterexample ends in one of them).
    """
    from gnc.lowering.elaboration import Env, Semantics

    cex = result_json.get("counterexample")
    if result_json.get("verdict") != "unsafe" or not cex:
        raise _err("RT041", f"--scenario: the verdict is {result_json.get('verdict')!r}: there is no counterexample "
                            "to fly", help="a scenario is written only for an unsafe verdict")
    net = report.network
    steps = cex["steps"]
    path, t = [], Fraction(0)
    for st in steps:
        path.append({"locations": dict(st["locations"]), "t": str(t), "dwell": str(st["dwell"])})
        t += Fraction(str(st["dwell"]))
    last = steps[-1]["locations"]
    reason = None
    if region_index is not None and 0 <= region_index < len(unsafe_reasons):
        reason = unsafe_reasons[region_index]
    # which sensor estimates which health variable (the executive's binding)
    usv_sensor = {}
    for v in net.states.values():
        if v.is_discrete and v.category == "uncontrollable" and getattr(v, "estimator", None) is not None \
                and v.estimator.args:
            usv_sensor[v.name] = v.estimator.args[0]
    sensors = list(dict.fromkeys(usv_sensor.values()))
    sem = Semantics(report)
    failed: dict[str, set[str]] = {}
    degradations, notes = [], []
    # goal-location runs: consecutive steps with the same goals location
    runs: list[tuple[str, Fraction, Fraction]] = []  # (location, start, dwell)
    for p in path:
        loc = p["locations"].get(GOALS)
        if runs and runs[-1][0] == loc:
            runs[-1] = (loc, runs[-1][1], runs[-1][2] + Fraction(p["dwell"]))
        else:
            runs.append((loc, Fraction(p["t"]), Fraction(p["dwell"])))
    for i, (a, b) in enumerate(itertools.pairwise(steps)):
        for var, old in a["locations"].items():
            new = b["locations"].get(var)
            if var == GOALS or new == old:
                continue
            t_jump = Fraction(path[i]["t"]) + Fraction(str(a["dwell"]))
            loc = a["locations"].get(GOALS)
            run_index = max(k for k, r in enumerate(runs) if r[0] == loc and r[1] <= t_jump)
            _, start, dwell = runs[run_index]
            offset = t_jump - start
            faults = _faults_for(var, new, net, usv_sensor, sensors, sem, Env, failed, notes)
            degradations.append({
                "variable": var, "from": old, "to": new, "t": str(t_jump), "location": loc, "run": run_index,
                "offset": str(offset), "dwell": str(dwell),
                "fraction": float(offset / dwell) if dwell > 0 else 0.5, "faults": faults,
            })
    timed = {}
    for g in net.goals.values():
        bounds = sem.timed(g)
        if bounds is not None:
            lb, ub = bounds
            timed[g.name] = [str(lb), None if ub is None else str(ub)]
    timings = [{"from": str(tm.source), "to": str(tm.target),
                "bounds": [None if tm.lo is None else str(tm.lo), None if tm.hi is None else str(tm.hi)]}
               for tm in net.timings]
    return {
        "format": FORMAT,
        "mission": {"file": os.path.basename(file), "sha256": _sha256(file)},
        "verdict": "unsafe",
        "region": _region(region_index, reason, last, unsafe_reasons, unsafe_locations),
        "parameters": dict(cex.get("parameters") or {}),
        "path": path,
        "runs": [{"location": loc, "t": str(s), "dwell": str(d)} for loc, s, d in runs],
        "degradations": degradations,
        "timed_goals": timed,
        "timings": timings,
        "notes": notes,
    }


def _region(index, reason, last, reasons=(), unsafe_locations=None) -> dict:
    """The region a flight is compared with.

    Most derived regions are location tuples the run must enter: the counterexample's last one
    (``locations``) and, under ``any``, the locations named by each unsafe disjunct of the same
    set (the flight may reach the set in another of its disjuncts).  A region of a safing that no
    fault justifies is the *pre-state* of the jump to Safing (a goal location with the timeout's or
    the constraint's guard); what the flight must show is that jump, so the target is Safing with
    the same levels.
    """
    locations = dict(last)
    region = {"index": index, "reason": reason, "locations": locations}
    from gnc.lowering.automata import UNJUSTIFIED_SUFFIX

    if reason and reason.endswith(UNJUSTIFIED_SUFFIX):
        region["from"] = locations.get(GOALS)
        locations[GOALS] = SAFING
    elif reason is not None and unsafe_locations is not None:
        region["any"] = [dict(locs) for r, locs in zip(reasons, unsafe_locations) if r == reason]
    return region


def _faults_for(var, level, net, usv_sensor, sensors, sem, Env, failed, notes) -> list[dict]:
    """Sensor faults under which ``var`` is estimated at ``level`` (smallest set, extending the last)."""
    domain = net.states[var].domain
    levels = list(domain.levels)
    if var in usv_sensor:
        sensor = usv_sensor[var]
        low = sorted(levels, key=domain.rank)
        mode = "fail" if domain.rank(level) <= domain.rank(low[min(1, len(low) - 1)]) else "degrade"
        failed.setdefault(var, set()).add(sensor)
        return [{"sensor": sensor, "mode": mode}]
    already = set().union(*failed.values()) if failed else set()
    rest = [s for s in sensors if s not in already]
    for k in range(len(rest) + 1):
        for extra in itertools.combinations(rest, k):
            down = already | set(extra)
            base = {v: ("FAILED" if s in down else "GOOD") for v, s in usv_sensor.items()}
            try:
                got = sem.level(var, Env(base))
            except Exception:  # a rule reading something a flight cannot fix (continuous): give up here
                got = None
            if got == level:
                failed.setdefault(var, set()).update(extra)
                return [{"sensor": s, "mode": "fail"} for s in sensors if s in extra]
    notes.append(f"no combination of sensor failures gives {var} = {level}")
    return []


def _sha256(path) -> str | None:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return None


def write_scenario(path, report, result_json: dict, region_index, unsafe_reasons, file: str,
                   unsafe_locations: Sequence[dict] | None = None) -> dict:
    """Write the scenario of an unsafe answer to ``path`` (atomically) and return it."""
    data = make_scenario(report, result_json, region_index, unsafe_reasons, file, unsafe_locations)
    write_atomic(path, json.dumps(data, indent=2) + "\n")
    return data


def check_hook(path, report, result, lowered) -> None:
    """``gnc check --scenario FILE``: write the scenario of an unsafe verdict (a note otherwise)."""
    import sys

    if result.counterexample is None:
        print(f"gnc: note: verdict {result.verdict}: no counterexample, so no scenario was written to {path}",
              file=sys.stderr)
        return
    write_scenario(path, report, result.to_json(), result.counterexample.unsafe_disjunct,
                   lowered.unsafe_reasons, report.network.file,
                   [dict(d.locations) for d in lowered.system.unsafe.disjuncts])
    print(f"gnc: scenario written to {path} (fly it with gnc run {report.network.file} --scenario {path})",
          file=sys.stderr)


def load_scenario(path, mission_file: str | None = None) -> tuple[dict, list[Diagnostic]]:
    """Read a scenario file; warnings when it was written for another version of the mission."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise _err("RT040", f"cannot read scenario {str(path)!r}: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise _err("RT040", f"{str(path)!r} is not a gnc scenario (format {FORMAT!r})",
                   help="write one with gnc check MISSION.gn --scenario FILE")
    warnings = []
    if mission_file is not None:
        want = data.get("mission", {})
        if want.get("sha256") and want.get("sha256") != _sha256(mission_file):
            same_name = want.get("file") == os.path.basename(mission_file)
            msg = (f"scenario {str(path)!r} was written for {want.get('file')!r}"
                   + (" with other contents" if same_name else ""))
            if not same_name:
                raise _err("RT042", msg, help="fly it with the mission it was written for")
            warnings.append(Diagnostic("RT042", msg + "; flying it anyway", severity="warning"))
    return data, warnings


# ---------------------------------------------------------------------------- flying (gnc run)


@dataclass
class Flown:
    """A flown scenario: the injections used, whether the region was reached, and why not."""

    injections: tuple
    reached: bool
    t_reached: float | None
    region: dict
    explanation: list[str] = field(default_factory=list)
    placements: list[dict] = field(default_factory=list)
    result: object = None

    def to_json(self) -> dict:
        return {"region": self.region, "injections": [str(i) for i in self.injections], "reached": self.reached,
                "t_reached": self.t_reached, "placements": self.placements, "explanation": self.explanation}

    def text(self) -> str:
        where = " & ".join(f"{k}={v}" for k, v in self.region["locations"].items())
        lines = [f"scenario: injections {', '.join(str(i) for i in self.injections) or '(none)'}"]
        for p in self.placements:
            if "problem" in p:
                lines.append(f"  {p['variable']} {p['from']} -> {p['to']}: {p['problem']}")
                continue
            lines.append(f"  {p['variable']} {p['from']} -> {p['to']} at {p['fraction']:.0%} of {p['location']} in the "
                         f"model, placed at {p['placed']:.0%} of it: target t = {p['t_target']:.2f} s, "
                         f"{p['sensor']}_{p['mode']} detected {p['latency']:.2f} s after injection")
        if self.reached:
            alternatives = self.region.get("any") or []
            what = f"the unsafe region ({where})" if len(alternatives) <= 1 else \
                f"{self.region['reason']} (the counterexample ends in ({where}))"
            lines.append(f"scenario: reached {what} at t = {self.t_reached:.2f} s, as the counterexample does")
        else:
            lines.append(f"scenario: did NOT reach the unsafe region ({where})")
        lines += [f"  why: {e}" for e in self.explanation]
        return "\n".join(lines)


def _time_point(result, point: str) -> float | None:
    """When the time point ``start(G)`` / ``end(G)`` occurred in a flight: the first visit in which
    ``G`` runs, or the first visit after the last one in which it runs (the flight's end)."""
    kind, _, rest = point.partition("(")
    goal = rest.rstrip(")")
    visits = list(result.visits)
    runs = [k for k, v in enumerate(visits) if goal in v.running]
    if not runs:
        return None
    if kind == "start":
        return visits[runs[0]].t
    k = runs[-1] + 1
    if k < len(visits):
        return visits[k].t
    return result.t_end if result.t_fail is None else None


def _visit_spans(result) -> list[tuple[str, float, float]]:
    spans = []
    visits = list(result.visits)
    for k, v in enumerate(visits):
        end = visits[k + 1].t if k + 1 < len(visits) else (result.t_fail if result.t_fail is not None else result.t_end)
        spans.append((v.name, v.t, end))
    if result.t_fail is not None:
        spans.append((SAFING, result.t_fail, result.t_end))
    return spans


def resolve(mission, scenario: dict, seed: int = 0, max_time: float = 600.0, fraction: float | None = None,
            nominal=None, latencies: dict | None = None, backend: str = "auto"):
    """The injections of ``scenario`` in simulated time, and how each was placed.

    A nominal flight locates the counterexample's goal-location runs (a run it never enters is
    looked for again on the flight with the faults placed so far: they may lead to another
    tactic); a calibration flight per fault measures its detection latency; each fault is
    injected that much before its target.
    ``fraction`` places every degradation at that fraction of its location instead of the
    counterexample's; ``nominal`` and ``latencies`` (a cache, sensor -> s) save flights; ``backend``
    is the filter bank's (:class:`~gnc.runtime.driver.DriverConfig`).
    """
    from gnc.runtime.driver import DriverConfig
    from gnc.runtime.executive import ExecutiveConfig
    from gnc.runtime.faults import Injection

    config = ExecutiveConfig(driver=DriverConfig(backend=backend), max_time=max_time)
    if nominal is None:
        nominal = mission.fly((), seed=seed, config=config)
    latencies = {} if latencies is None else latencies
    runs = scenario.get("runs", [])
    matched = _match(runs, nominal)
    injections, placements = [], []
    done: set[str] = set()
    refined = 0  # injections the current ``matched`` was flown with
    for d in scenario.get("degradations", []):
        span = matched.get(d["run"])
        if span is None and len(injections) > refined:
            # the faults placed so far may lead where the nominal flight does not go (another
            # tactic): locate the remaining runs on the flight with those faults
            refined = len(injections)
            matched = _match(runs, mission.fly(tuple(injections), seed=seed, config=config))
            span = matched.get(d["run"])
        if span is None:
            flight = "the nominal flight" if not refined else "the flight with the faults placed before"
            placements.append({**_pl(d), "t_target": float("nan"), "latency": 0.0,
                               "problem": f"{flight} never enters {d['location']}"})
            continue
        t0, t1 = span
        dur = max(t1 - t0, 0.0)
        frac = min(max(float(d["fraction"]), 0.1), 0.9) if fraction is None else fraction
        t_target = t0 + frac * dur
        for f in d["faults"]:
            if f["sensor"] in done:
                continue
            done.add(f["sensor"])
            key = f"{f['sensor']}_{f['mode']}"
            if key not in latencies:
                latencies[key] = _latency(mission, f, t_target, d, seed, config)
            latency = latencies[key]
            t_inj = round(max(t_target - latency, 0.0), 2)
            injections.append(Injection(f["sensor"], f["mode"], t_inj))
            placements.append({**_pl(d), "placed": frac, "sensor": f["sensor"], "mode": f["mode"], "t_target": t_target,
                               "latency": latency, "t_injected": t_inj, "span": [t0, t1]})
    return tuple(injections), placements, nominal


def _match(runs: list[dict], flight) -> dict[int, tuple[float, float]]:
    """The counterexample's runs of goal locations matched, in order, to ``flight``'s visits."""
    spans = _visit_spans(flight)
    matched: dict[int, tuple[float, float]] = {}
    k = 0
    for i, r in enumerate(runs):
        for j in range(k, len(spans)):
            if spans[j][0] == r["location"]:
                matched[i] = (spans[j][1], spans[j][2])
                k = j + 1
                break
    return matched


def sample_cases(mission, scenario: dict, n: int, seeds: Sequence[int], max_time: float = 600.0):
    """Cases sampling the counterexample's unsafe timing: every degradation placed at fractions
    ``k / (n + 1)`` of its location (``k = 1 .. n``), each flown with every seed.

    The unsafe parameter region lets each degradation happen anywhere in its location (the
    parameters bound when health may degrade); this samples that freedom in simulated time.
    Returns ``(cases, fractions)`` with ``fractions[i]`` the placement of ``cases[i]``.
    """
    from gnc.runtime.campaign import Case
    from gnc.runtime.executive import ExecutiveConfig

    nominal = mission.fly((), seed=seeds[0], config=ExecutiveConfig(max_time=max_time))
    latencies: dict = {}
    resolve(mission, scenario, seeds[0], max_time, 0.5, nominal, latencies)  # calibrate once, mid-location
    cases, fractions = [], []
    for k in range(1, n + 1):
        frac = round(k / (n + 1), 4)
        injections, _, _ = resolve(mission, scenario, seeds[0], max_time, frac, nominal, latencies)
        for seed in seeds:
            cases.append(Case.of(list(injections), seed))
            fractions.append(frac)
    return cases, fractions


def _pl(d: dict) -> dict:
    return {k: d[k] for k in ("variable", "from", "to", "location", "fraction")}


def _latency(mission, fault: dict, t: float, d: dict, seed: int, config) -> float:
    """How long after a ``fault`` at ``t`` the executive's level of ``d['variable']`` leaves ``d['from']``."""
    from gnc.runtime.faults import Injection

    res = mission.fly((Injection(fault["sensor"], fault["mode"], t),), seed=seed, config=config)
    var = d["variable"]
    for e in res.events:
        if e.kind == "health" and e.t >= t - 1e-9 and e.message.startswith(f"{var} "):
            return round(e.t - t, 3)
    col = res.trace.columns.get(f"health_{fault['sensor']}")
    if col is not None:
        import numpy as np

        ts = res.trace.columns["t"]
        hit = np.flatnonzero((ts >= t) & (col < 3))
        if hit.size:
            return round(float(ts[hit[0]]) - t, 3)
    return 1.0


def _level_names(net, var: str) -> dict[int, str]:
    dom = net.states[var].domain
    return {dom.rank(level): level for level in dom.levels}


def reached_at(result, net, region: dict) -> float | None:
    """The first time the flight is in the region: the counterexample's location tuple, or any
    disjunct of the same unsafe set (``region["any"]``; goal location and levels)."""
    cols = result.trace.columns
    ts = cols["t"]
    loc_col = cols.get("location")
    visits = list(result.visits)
    wants = [region["locations"]] + list(region.get("any") or [])
    names = {v: _level_names(net, v) for want in wants for v in want if v != GOALS and v in net.states}

    def inside(want: dict, goal_loc, i: int) -> bool:
        """Row ``i`` is in the goal location and at the levels ``want`` names."""
        return all(goal_loc == level if v == GOALS else
                   (col := cols.get(f"level_{v}")) is not None and names[v].get(int(col[i])) == level
                   for v, level in want.items())

    for i, t in enumerate(ts):
        goal_loc = SAFING if result.t_fail is not None and t >= result.t_fail - 1e-9 else (
            visits[int(loc_col[i])].name if loc_col is not None and 0 <= int(loc_col[i]) < len(visits) else None)
        if any(inside(want, goal_loc, i) for want in wants):
            return float(t)
    return None


def fly_scenario(mission, scenario: dict, seed: int = 0, max_time: float = 600.0,
                 backend: str = "auto") -> Flown:
    """Fly ``scenario`` and compare with the counterexample (see the module doc)."""
    from gnc.runtime.driver import DriverConfig
    from gnc.runtime.executive import ExecutiveConfig

    injections, placements, nominal = resolve(mission, scenario, seed, max_time, backend=backend)
    config = ExecutiveConfig(driver=DriverConfig(backend=backend), max_time=max_time)
    result = mission.fly(injections, seed=seed, config=config)
    net = mission.report.network
    region = scenario["region"]
    t = reached_at(result, net, region)
    flown = Flown(injections, t is not None, t, region, placements=placements, result=result)
    if t is None:
        flown.explanation = _why_not(result, nominal, scenario, placements, net)
    return flown


def _why_not(result, nominal, scenario, placements, net) -> list[str]:
    why = []
    want = scenario["region"]["locations"]
    spans = _visit_spans(result)
    for note in scenario.get("notes", []):
        why.append(f"no fault gives the level: {note}")
    for p in placements:
        if "problem" in p:
            why.append(f"the model's nondeterminism: {p['problem']} (the counterexample's path is not the runtime's)")
            continue
        var, to = p["variable"], p["to"]
        ev = next((e for e in result.events if e.kind == "health" and e.message.startswith(f"{var} ")
                   and e.t >= p["t_injected"] - 1e-9), None)
        if ev is None:
            why.append(f"{var} never left {p['from']} in the flight after {p['sensor']}_{p['mode']}@t={p['t_injected']:g}: "
                       "the health vote did not see the fault as the model's degradation")
            continue
        at = next((name for name, a, b in spans if a <= ev.t < b), spans[-1][0] if spans else "?")
        if at != p["location"]:
            why.append(f"the model's nondeterminism: the counterexample degrades {var} to {to} during "
                       f"{p['location']}, but the flight detected the fault at t = {ev.t:.2f} s, in {at} "
                       f"(the model lets health degrade at any instant; the runtime sees a fault only "
                       f"through the health vote's detection latency)")
    if want.get(GOALS) == SAFING and result.t_fail is None:
        reason = scenario["region"].get("reason", "")
        slower = "the model reaches it only by driving slower than the simulated rover does (the model's speed interval)"
        timings = [tm for tm in scenario.get("timings", [])
                   if f"{tm['from']} -> {tm['to']}" in reason and tm["bounds"][1] is not None]
        for tm in timings:  # the region is a missed timing constraint: its span in the flight
            a, b = _time_point(nominal, tm["from"]), _time_point(nominal, tm["to"])
            if a is not None and b is not None and b - a < _num(tm["bounds"][1]):
                why.append(f"a bound the runtime never reaches: {tm['from']} -> {tm['to']} took {b - a:.2f} s in the "
                           f"flight, under its bound of {_num(tm['bounds'][1]):g} s; {slower}")
        timed = scenario.get("timed_goals", {})
        culprit = scenario["region"].get("from")
        for name, a, b in _visit_spans(nominal) if not timings else ():
            for goal, (lb, ub) in timed.items():
                if ub is None or goal not in name.split("_") or (culprit in timed and goal != culprit):
                    continue
                if b - a < _num(ub):
                    why.append(f"a bound the runtime never reaches: {goal} ran {b - a:.2f} s in the flight, "
                               f"under its timeout of {_num(ub):g} s; the model reaches the timeout only by driving "
                               "slower than the simulated rover does (the model's speed interval)")
    if result.t_fail is not None and want.get(GOALS) != SAFING:
        why.append(f"the flight safed first (t = {result.t_fail:.2f} s, {result.safed_by}: {result.reason})")
    if not why:
        path = " > ".join(n for n, _, _ in spans)
        why.append(f"the flight ended {result.outcome} without entering the region (its path: {path})")
    return why
