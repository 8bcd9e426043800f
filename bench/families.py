"""Generated HyTech model families for the peer benchmark (``bench_peer.py``), ARCH-COMP-like shapes.

Each generator returns HyTech text (gnc's reader parses it; ``gnc.backends.phaver.to_phaver``
translates it for a PHAVer-family tool).  Every family has a *safe* variant and an *unsafe* one
(``unsafe=True``) whose violation is real, so both answers are exercised.

``fischer(n)``
    Fischer's timed mutual exclusion with ``n`` processes (clocks ``x_i``, the shared discrete
    ``k``): a process writes its id within ``a = 1`` of the request and enters the critical section
    after more than ``b = 2`` if ``k`` still holds its id.  Safe since ``a < b``; the unsafe variant
    waits only ``> 1/2``.  Unsafe region: two processes critical (ARCH's FISC instances).
``platoon(n)``
    a sampled-data cruise controller for ``n`` followers (adaptive-cruise-control style): gap
    ``g_i`` to the car ahead changes at ``dg in [-2, -1]`` while closing and ``[1, 2]`` while
    opening; every ``T = 1`` a controller tick (a label all share) lets each follower choose its
    mode from its gap (open below 8, close above 12, keep between).  Unsafe: some gap below 2.
    The unsafe variant samples every ``T = 6``: a gap just above 12 closes by up to 12 before the next tick.
``ttes(n)``
    time-triggered clock synchronisation of ``n`` nodes (like ARCH's TTES): local clocks drifting
    at ``[99/100, 101/100]``; a node whose clock reaches the round length 10 waits; the ``round``
    label, taken by all nodes at once, resets every clock.  Unsafe: two clocks in the running
    phase more than ``D`` apart -- safe for ``D = 1/2`` (drift at most 2/10 per round), unsafe for
    ``D = 1/10``.
``chain(n)``
    the goal-network chain of ``bench_checker.py`` (two tactics per checkpoint, a degrading
    health, parameters alpha, beta); its mutant keeps driving on Poor.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def _question(init: str, unsafe: list[str]) -> str:
    return f"""var init_reg, final_reg: region;
init_reg := {init};
final_reg := {(chr(10) + '  | ').join(unsafe)};
if empty(reach forward from init_reg endreach & final_reg) then prints "safe"; endif;
"""


def fischer(n: int, unsafe: bool = False) -> str:
    wait = "1/2" if unsafe else "2"
    parts = [f"-- Fischer's protocol, {n} processes{' (unsafe: waits only > 1/2)' if unsafe else ''}",
             f"var {', '.join(f'x{i}' for i in range(1, n + 1))}: clock; k: discrete;"]
    for i in range(1, n + 1):
        others = []
        if i > 1:
            others.append(f"  when k >= 1 & k < {i} goto idle;")
        if i < n:
            others.append(f"  when k > {i} goto idle;")
        parts.append(f"""automaton p{i}
synclabs: ;
initially idle;
loc idle: while True wait {{}}
  when k = 0 do {{x{i}' = 0}} goto request;
loc request: while x{i} <= 1 wait {{}}
  when True do {{x{i}' = 0, k' = {i}}} goto check;
loc check: while True wait {{}}
  when x{i} > {wait} & k = {i} goto critical;
  when k = 0 goto idle;
{chr(10).join(others)}
loc critical: while True wait {{}}
  when True do {{k' = 0}} goto idle;
end""")
    init = " & ".join(f"loc[p{i}] = idle" for i in range(1, n + 1)) + " & k = 0"
    bad = [f"loc[p{i}] = critical & loc[p{j}] = critical" for i in range(1, n + 1) for j in range(i + 1, n + 1)]
    return "\n".join(parts) + "\n" + _question(init, bad)


def platoon(n: int, unsafe: bool = False) -> str:
    period = 6 if unsafe else 1
    gaps = ", ".join(f"g{i}" for i in range(1, n + 1))
    parts = [f"-- a sampled platoon of {n} followers, controller period {period}",
             f"var {gaps}: analog; c: clock;",
             f"""automaton ctl
synclabs: tick;
initially run & c = 0;
loc run: while c <= {period} wait {{}}
  when c = {period} sync tick do {{c' = 0}} goto run;
end"""]
    for i in range(1, n + 1):
        g = f"g{i}"
        parts.append(f"""automaton car{i}
synclabs: tick;
initially keep & {g} = 10;
loc keep: while {g} >= 0 wait {{d{g} in [-1/2, 1/2]}}
  when {g} < 8 sync tick goto opening;
  when {g} > 12 sync tick goto closing;
  when {g} >= 8 & {g} <= 12 sync tick goto keep;
loc opening: while {g} >= 0 wait {{d{g} in [1, 2]}}
  when {g} < 8 sync tick goto opening;
  when {g} > 12 sync tick goto closing;
  when {g} >= 8 & {g} <= 12 sync tick goto keep;
loc closing: while {g} >= 0 wait {{d{g} in [-2, -1]}}
  when {g} < 8 sync tick goto opening;
  when {g} > 12 sync tick goto closing;
  when {g} >= 8 & {g} <= 12 sync tick goto keep;
end""")
    init = "loc[ctl] = run & c = 0 & " + " & ".join(f"loc[car{i}] = keep & g{i} = 10" for i in range(1, n + 1))
    bad = [f"g{i} < 2" for i in range(1, n + 1)]
    return "\n".join(parts) + "\n" + _question(init, bad)


def ttes(n: int, unsafe: bool = False) -> str:
    bound = "1/10" if unsafe else "1/2"
    clocks = ", ".join(f"x{i}" for i in range(1, n + 1))
    parts = [f"-- time-triggered synchronisation of {n} nodes, bound {bound}", f"var {clocks}: analog;"]
    for i in range(1, n + 1):
        x = f"x{i}"
        parts.append(f"""automaton node{i}
synclabs: round;
initially running & {x} = 0;
loc running: while {x} <= 10 wait {{d{x} in [99/100, 101/100]}}
  when {x} >= 10 goto waiting;
loc waiting: while {x} <= 11 wait {{d{x} in [99/100, 101/100]}}
  when True sync round do {{{x}' = 0}} goto running;
end""")
    init = " & ".join(f"loc[node{i}] = running & x{i} = 0" for i in range(1, n + 1))
    bad = [f"loc[node{i}] = running & loc[node{j}] = running & x{i} - x{j} > {bound}"
           for i in range(1, n + 1) for j in range(1, n + 1) if i != j]
    return "\n".join(parts) + "\n" + _question(init, bad)


def chain(n: int, unsafe: bool = False) -> str:
    from bench_checker import chain as _chain

    return _chain(n, mutant=unsafe)


FAMILIES = {"chain": chain, "fischer": fischer, "platoon": platoon, "ttes": ttes}
