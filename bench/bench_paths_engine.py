"""Time the path engine: the paper's Fig. 8 and a generated chain of N checkpoints.

Chain model: goals visits checkpoints 1..N; at each it picks tactic A (health still GOOD,
s < alpha) or tactic B (s >= alpha), each leg taking between 1 and 2 time units (clock c);
health degrades GOOD -> FAIR at s >= alpha (s rising at rate [0, 1]) and goals reacts in every
location.  Unsafe: tactic A while health is FAIR.  Safe for every alpha.

Run: PYTHONPATH=src python bench/bench_paths_engine.py [N ...]
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from gnc.backends.reach import paths
from gnc.parser.hytech import read_hytech, read_hytech_file

ROOT = Path(__file__).resolve().parents[1]


def chain(n: int) -> str:
    locs = []
    for k in range(1, n + 1):
        for tac in "AB":
            nxt = []
            if k < n:
                nxt.append(f"  when c >= 1 & s < alpha do {{c' = 0}} goto A{k + 1};")
                nxt.append(f"  when c >= 1 & s >= alpha do {{c' = 0}} goto B{k + 1};")
            else:
                nxt.append("  when c >= 1 goto Done;")
            react = f"  when True sync Fair goto B{k};"  # the fault response: switch to tactic B
            locs.append(f"loc {tac}{k}: while c <= 2 wait {{}}\n" + "\n".join(nxt) + "\n" + react)
    body = "\n".join(locs)
    return f"""
var c: clock; s: analog; alpha: parameter;
automaton health
synclabs: Fair;
initially GOOD & s = 0;
loc GOOD: while s <= alpha wait {{ds in [0, 1]}}
  when s >= alpha sync Fair goto FAIR;
loc FAIR: while True wait {{ds in [0, 1]}}
end
automaton goals
synclabs: Fair;
initially A1 & c = 0;
{body}
loc Done: while True wait {{}}
  when True sync Fair goto Done;
end
var i, b: region;
i := loc[goals] = A1 & loc[health] = GOOD & c = 0 & s = 0 & alpha >= 0;
b := {' | '.join(f'loc[goals] = A{k} & loc[health] = FAIR' for k in range(1, n + 1))};
if empty(reach forward from i endreach & b) then prints "safe"; endif;
"""


def timed(system):
    t0 = time.perf_counter()
    result = paths.check(system)
    return result, time.perf_counter() - t0


def main(sizes: list[int]) -> None:
    fig8 = read_hytech_file(str(ROOT / "tests/data/fig8.hy"))
    best = min(timed(fig8)[1] for _ in range(5))
    result, _ = timed(fig8)
    print(f"fig8: {result.verdict}, {result.stats.symbolic_states} states, {result.stats.iterations} LPs, "
          f"best of 5: {best * 1000:.1f} ms")
    previous = None
    for n in sizes:
        result, seconds = timed(read_hytech(chain(n), f"chain{n}.hy"))
        growth = "" if previous is None else f"  x{seconds / previous:.2f}"
        print(f"chain N={n:3d}: {result.verdict}, {result.stats.symbolic_states:5d} states, "
              f"{result.stats.iterations:6d} LPs, {seconds:8.3f} s{growth}")
        previous = seconds


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [1, 2, 4, 8, 16])
