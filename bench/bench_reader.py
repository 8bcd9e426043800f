"""The HyTech reader: CPU time per token of the fast front end against lark's LALR path.

Usage::

    PYTHONPATH=src python bench/bench_reader.py                 # chain N = 32..256, 400 disjuncts, ttes 20
    PYTHONPATH=src python bench/bench_reader.py --repeat 5

Per model: its tokens, then for each path (``lalr``: lark's parser and the reader,
``read_hytech_lalr``; ``fast``: the hand-written tokenizer and parser and the same reader,
``read_hytech_fast``) the CPU seconds of one read (the best of ``--repeat``, ``time.process_time``,
lark's tables already loaded) and the microseconds per token, split into parsing (text to the
reader's tree) and the rest (tree to IR, the same code for both); the last column is lalr / fast.
``chain N=133`` has the 400-disjunct unsafe region (1 + 3N disjuncts); "asked twice" adds the
``print ... hide non_parameters in ... endhide`` of the same question, as HyTech files often do.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))


def models() -> list[tuple[str, str]]:
    import families

    out = [(f"chain N={n}", families.chain(n)) for n in (32, 64, 128, 256)]
    out.append(("chain N=133 (400 disjuncts)", families.chain(133)))
    out.append(("the same, asked twice", families.chain(133) + "print omit all locations hide non_parameters in "
                "reach forward from init_reg endreach & final_reg endhide;\n"))
    out.append(("chain-u N=128", families.chain(128, unsafe=True)))
    out.append(("ttes N=20 (380 disjuncts)", families.ttes(20)))
    out.append(("fischer N=6", families.fischer(6)))
    return out


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.process_time()
        fn()
        times.append(time.process_time() - t0)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    from gnc.parser import hytech_fast
    from gnc.parser.hytech import _parser, read_hytech_fast, read_hytech_lalr

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    _parser()  # the LALR tables, from the user cache
    print(f"best of {args.repeat}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    print(f"{'model':28s} {'tokens':>7s} {'lalr s':>7s} {'parse':>6s} {'rest':>6s} {'us/tok':>7s}"
          f" {'fast s':>7s} {'parse':>6s} {'rest':>6s} {'us/tok':>7s} {'ratio':>6s}")
    for name, text in models():
        tokens = len(hytech_fast.tokenize(text)[0]) - 1
        assert read_hytech_fast(text) == read_hytech_lalr(text)
        lalr = best(lambda: read_hytech_lalr(text), args.repeat)
        lalr_parse = best(lambda: _parser().parse(text), args.repeat)
        fast = best(lambda: read_hytech_fast(text), args.repeat)
        fast_parse = best(lambda: hytech_fast.parse(text, "<input>"), args.repeat)
        us = 1e6 / tokens
        print(f"{name:28s} {tokens:7d} {lalr:7.3f} {lalr_parse * us:6.1f} {(lalr - lalr_parse) * us:6.1f}"
              f" {lalr * us:7.1f} {fast:7.3f} {fast_parse * us:6.1f} {(fast - fast_parse) * us:6.1f}"
              f" {fast * us:7.1f} {lalr / fast:6.1f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
