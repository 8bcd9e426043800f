"""``--timeout`` is a real bound for both engines: inconclusive (exit 3), at most ~1 s late.

The bounds are on processor time, which a loaded machine does not stretch; the wall-clock lateness
is measured by ``bench/bench_timeout.py``."""

from __future__ import annotations

import importlib.util
import time
from pathlib import Path

import pytest

from gnc.backends.reach.policy import Budget, decide
from gnc.backends.reach.paths import Limits
from gnc.cli import main

MULTI = Path(__file__).resolve().parents[2] / "examples" / "multi_fault.gn"
LIMIT = 0.3


def _lowered():
    from gnc.lowering.automata import lower
    from gnc.parser.loader import load_file
    from gnc.pipeline import analyse

    return lower(analyse(load_file(MULTI))).system


ENGINES = ["paths"]
if importlib.util.find_spec("ppl") is not None:
    ENGINES.append("fixpoint")


@pytest.mark.parametrize("engine", ENGINES)
def test_timeout_bounds_the_whole_analysis(engine):
    # multi_fault.gn takes seconds (fixpoint) to minutes (paths); each state's expansion is many
    # LPs or polyhedra and the path engine then computes a parameter region and a vacuity probe:
    # all of it must fit the limit, with the answer inconclusive, not safe.
    system = _lowered()
    t = time.process_time()
    result = decide(system, engine, Budget(max_states=100_000, timeout=LIMIT))
    elapsed = time.process_time() - t
    assert result.verdict == "inconclusive"
    assert "time" in result.reason
    assert elapsed < LIMIT + 1.0, elapsed


def test_timeout_exit_code_3(capsys):
    code = main(["check", str(MULTI), "--engine", "paths", "--timeout", str(LIMIT)])
    out, _ = capsys.readouterr()
    assert code == 3 and "inconclusive: timeout after" in out


WIDE = """var x: clock; a, b: parameter;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= a wait {}
end
var init, bad: region;
init := loc[A] = L0 & x = 0 & a >= 0 & b >= 0;
bad := loc[A] = L0 & x >= 1;
print omit all locations hide non_parameters in reach forward from init endreach & bad endhide;
"""


def _wide(n: int):
    """One parametric location with ``n`` reachable unsafe disjuncts: one expansion is ``n`` LPs."""
    import dataclasses
    from fractions import Fraction

    from gnc.ir.automaton import Constraint, LinExpr
    from gnc.parser.hytech import read_hytech

    system = read_hytech(WIDE)
    d0 = system.unsafe.disjuncts[0]
    ds = tuple(dataclasses.replace(d0, constraints=(
        Constraint(LinExpr.of({"x": 1}, Fraction(-k, 7)), ">="),
        Constraint(LinExpr.of({"a": 1, "b": -1}, Fraction(-k, 5)), ">="))) for k in range(n))
    return dataclasses.replace(system, unsafe=dataclasses.replace(system.unsafe, disjuncts=ds))


def test_path_timeout_bounds_one_expansion_and_the_region():
    from gnc.backends.reach import paths

    system = _wide(4000)
    paths.check(system, Limits(timeout=LIMIT))  # warm up: the witness search imports its LP stack once
    t = time.process_time()
    result = paths.check(system, Limits(timeout=LIMIT))
    elapsed = time.process_time() - t
    # the hits found before the limit are exact: unsafe, with the region flagged incomplete
    assert result.verdict == "unsafe" and not result.unsafe_parameters_complete
    assert elapsed < LIMIT + 1.0, elapsed
