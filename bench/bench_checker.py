"""Time both reachability engines on generated families of goal-network-like automata.

Usage::

    PYTHONPATH=src python bench/bench_checker.py --quick        # N = 1..16, k = 1..3
    PYTHONPATH=src python bench/bench_checker.py                # N = 1..64, k = 1..4
    PYTHONPATH=src python bench/bench_checker.py --emit models/  # also write the .hy models

Families (HyTech text, read back by gnc's reader, so the reader is on the measured path too):

``chain``
    N checkpoints in sequence, two tactics each -- the Fig. 8 pattern repeated: tactic ``a`` needs
    health GOOD (``s < alpha``), tactic ``b`` health >= FAIR (``alpha <= s < beta``); a position
    ``x`` drives each leg at ``dx in [1/10, 1]`` to ``x = 6`` and is reset; health ``s`` degrades
    at ``ds in [0, 1]`` with parameters alpha, beta, and its labels are offered everywhere (the
    corrected, non-blocking form).  Unsafe: tactic ``a`` without GOOD, tactic ``b`` with POOR,
    Safing with GOOD.  Expected *safe*.  ``chain-mutant``: the last tactic ``b`` keeps driving on
    Poor -- expected *unsafe*.
``multi``
    a chain of 4 checkpoints and k independent degrading variables ``s_j`` (k health automata,
    labels ``Fair_j``/``Poor_j``, one tactic per checkpoint needing every health >= FAIR).
    Unsafe: a checkpoint with some health POOR, Safing with every health GOOD.  Expected *safe*.

Printed per run: family, size, engine, verdict, seconds, symbolic states, and the growth ratio
t(2N)/t(N) (or t(k+1)/t(k)).  A run that exceeds ``--timeout`` is reported as such and the family's
larger sizes are skipped for that engine.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def health_automaton(j: str = "", rate: str = "[0, 1]", alpha: str = "alpha", beta: str = "beta") -> str:
    s = f"s{j}"
    return f"""automaton health{j}
synclabs: Fair{j}, Poor{j};
initially GOOD & {s} = 1;
loc GOOD: while {s} <= {alpha} wait {{d{s} in {rate}}}
  when {s} >= {alpha} sync Fair{j} goto FAIR;
loc FAIR: while {s} <= {beta} wait {{d{s} in {rate}}}
  when {s} >= {beta} sync Poor{j} goto POOR;
loc POOR: while {s} >= {beta} wait {{d{s} = 0}}
end
"""


def chain(n: int, mutant: bool = False) -> str:
    """N checkpoints, two tactics each, one degrading health (see the module docstring)."""
    locs = []
    unsafe = ["loc[goals] = Safing & loc[health] = GOOD"]

    def entry(i: int) -> list[str]:
        if i > n:
            return ["  when x >= 6 do {x' = 0} goto Success;"]
        return [f"  when x >= 6 & s < alpha do {{x' = 0}} goto A{i};",
                f"  when x >= 6 & s >= alpha & s < beta do {{x' = 0}} goto B{i};"]

    locs.append("loc Start: while x <= 6 wait {dx in [1/10, 1]}")
    locs += entry(1)
    locs += ["  when True sync Fair goto Start;", "  when True sync Poor goto Safing;"]
    for i in range(1, n + 1):
        locs.append(f"loc A{i}: while x <= 6 wait {{dx in [1/10, 1]}}")
        locs += entry(i + 1)
        locs += ["  when True sync Fair goto Safing;", "  when True sync Poor goto Safing;"]
        locs.append(f"loc B{i}: while x <= 6 wait {{dx in [1/10, 1]}}")
        locs += entry(i + 1)
        locs.append(f"  when True sync Fair goto B{i};")
        if mutant and i == n:
            locs.append(f"  when True sync Poor goto B{i};  -- MUTATION: no fault response")
        else:
            locs.append("  when True sync Poor goto Safing;")
        unsafe += [f"loc[goals] = A{i} & loc[health] = FAIR", f"loc[goals] = A{i} & loc[health] = POOR",
                   f"loc[goals] = B{i} & loc[health] = POOR"]
    for end in ("Success", "Safing"):
        locs += [f"loc {end}: while True wait {{dx = 0}}",
                 f"  when True sync Fair goto {end};", f"  when True sync Poor goto {end};"]
    return f"""-- chain of {n} checkpoints, two tactics each{' (mutant)' if mutant else ''}
var x, s: analog; alpha, beta: parameter;
{health_automaton()}
automaton goals
synclabs: Fair, Poor;
initially Start & x = 0;
{chr(10).join(locs)}
end
var init_reg, final_reg: region;
init_reg := loc[goals] = Start & x = 0 & loc[health] = GOOD & s = 1;
final_reg := {(chr(10) + '  | ').join(unsafe)};
if empty(reach forward from init_reg endreach & final_reg) then prints "safe"; endif;
"""


def multi(k: int, n: int = 4) -> str:
    """A chain of ``n`` checkpoints with ``k`` degrading variables (see the module docstring)."""
    labels = [f"Fair{j}, Poor{j}" for j in range(1, k + 1)]
    locs = []
    for i in range(1, n + 1):
        nxt = f"C{i + 1}" if i < n else "Success"
        locs.append(f"loc C{i}: while x <= 6 wait {{dx in [1/10, 1]}}")
        locs.append(f"  when x >= 6 do {{x' = 0}} goto {nxt};")
        for j in range(1, k + 1):
            locs += [f"  when True sync Fair{j} goto C{i};", f"  when True sync Poor{j} goto Safing;"]
    for end in ("Success", "Safing"):
        locs.append(f"loc {end}: while True wait {{dx = 0}}")
        for j in range(1, k + 1):
            locs += [f"  when True sync Fair{j} goto {end};", f"  when True sync Poor{j} goto {end};"]
    svars = ", ".join(f"s{j}" for j in range(1, k + 1))
    params = ", ".join(f"alpha{j}, beta{j}" for j in range(1, k + 1))
    healths = "\n".join(health_automaton(str(j), alpha=f"alpha{j}", beta=f"beta{j}") for j in range(1, k + 1))
    init = " & ".join(f"loc[health{j}] = GOOD & s{j} = 1" for j in range(1, k + 1))
    unsafe = [f"loc[goals] = C{i} & loc[health{j}] = POOR" for i in range(1, n + 1) for j in range(1, k + 1)]
    unsafe.append("loc[goals] = Safing & " + " & ".join(f"loc[health{j}] = GOOD" for j in range(1, k + 1)))
    return f"""-- chain of {n} checkpoints with {k} degrading variables
var x, {svars}: analog; {params}: parameter;
{healths}
automaton goals
synclabs: {', '.join(labels)};
initially C1 & x = 0;
{chr(10).join(locs)}
end
var init_reg, final_reg: region;
init_reg := loc[goals] = C1 & x = 0 & {init};
final_reg := {(chr(10) + '  | ').join(unsafe)};
if empty(reach forward from init_reg endreach & final_reg) then prints "safe"; endif;
"""


def run_engine(engine: str, system, timeout: float, max_states: int):
    t0 = time.perf_counter()
    if engine == "paths":
        from gnc.backends.reach.paths import Limits, check

        res = check(system, Limits(max_states=max_states, timeout=timeout))
    else:
        from gnc.backends.reach import fixpoint

        res = fixpoint.check(system, max_states=max_states, timeout=timeout)
    return res, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Time gnc's two reachability engines on generated families.")
    ap.add_argument("--quick", action="store_true", help="small sizes only (N <= 16, k <= 3)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per run before giving up")
    ap.add_argument("--max-states", type=int, default=200_000)
    ap.add_argument("--engines", default="paths,fixpoint")
    ap.add_argument("--families", default="chain,chain-mutant,multi")
    ap.add_argument("--emit", help="write the generated .hy models into this directory")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(ROOT / "src"))
    from gnc.parser.hytech import read_hytech

    sizes = [1, 2, 4, 8, 16] if args.quick else [1, 2, 4, 8, 16, 32, 64]
    ks = [1, 2, 3] if args.quick else [1, 2, 3, 4]
    families = [("chain", s, lambda s: chain(s)) for s in sizes]
    families += [("chain-mutant", s, lambda s: chain(s, mutant=True)) for s in sizes]
    families += [("multi", k, multi) for k in ks]
    engines = args.engines.split(",")
    wanted = set(args.families.split(","))
    families = [f for f in families if f[0] in wanted]
    print(f"{'family':13s} {'size':>4s} {'engine':9s} {'verdict':12s} {'seconds':>9s} {'states':>8s} {'growth':>7s}")
    previous: dict[tuple[str, str], float] = {}
    gave_up: set[tuple[str, str]] = set()
    for family, size, make in families:
        text = make(size)
        if args.emit:
            Path(args.emit).mkdir(parents=True, exist_ok=True)
            (Path(args.emit) / f"{family}_{size}.hy").write_text(text)
        system = read_hytech(text, f"{family}_{size}.hy")
        for engine in engines:
            if (family, engine) in gave_up:
                continue
            res, dt = run_engine(engine, system, args.timeout, args.max_states)
            prev = previous.get((family, engine))
            growth = f"{dt / prev:7.2f}" if prev else "      -"
            previous[(family, engine)] = dt
            print(f"{family:13s} {size:4d} {engine:9s} {res.verdict:12s} {dt:9.3f} {res.stats.symbolic_states:8d} {growth}",
                  flush=True)
            if dt >= args.timeout:
                # over budget (an engine may finish its current step after the deadline): the
                # larger sizes of this family would only be slower
                gave_up.add((family, engine))
    return 0


if __name__ == "__main__":
    sys.exit(main())
