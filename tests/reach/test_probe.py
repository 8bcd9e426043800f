"""The polyhedral vacuity probe explores the path engine's nodes and answers its questions.

:class:`gnc.backends.reach.probe.Probe` replaced the path engine's exploration behind the vacuity
warnings (HY201-HY203): on generated automata and on every HyTech model of the tests and the
examples, under the same bound on symbolic states, both visit the same nodes (states counted per
dwell mode, the same tuples) and report the same blocked labels (in the same order), the same
time-locks with the same supremum of the dwell, and the same unsafe hits along the same trails.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

pytest.importorskip("ppl")

sys.path.insert(0, str(Path(__file__).parent))
from automata_gen import small_systems  # noqa: E402

from gnc.backends.reach.paths import Limits, PathEngine  # noqa: E402
from gnc.backends.reach.probe import Probe  # noqa: E402
from gnc.parser.hytech import read_hytech_file  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
MODELS = sorted((ROOT / "tests" / "data").glob("*.hy")) + sorted((ROOT / "examples" / "hytech").glob("*.hy"))


def _summary(outcome) -> tuple:
    return (outcome.complete, outcome.states, sorted(outcome.reached),
            [(locs, b.label, b.offering, b.blocking, can) for locs, b, can in outcome.blocked],
            sorted(outcome.timelocks),
            sorted((h.disjunct, tuple(r.locs for r in h.trail)) for h in outcome.hits))


def _agree(system, max_states: int = 40) -> None:
    limits = Limits(max_states=max_states, timeout=None)
    paths = PathEngine(system, limits).explore(stop_at_first=False, watch_blocking=True)
    probe = Probe(system, limits).explore(watch_blocking=True)
    assert _summary(probe) == _summary(paths)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_systems())
def test_probe_agrees_with_the_path_engine_on_generated_automata(system):
    _agree(system)


@pytest.mark.parametrize("path", MODELS, ids=lambda p: p.name)
def test_probe_agrees_with_the_path_engine_on_the_models(path):
    _agree(read_hytech_file(str(path)), max_states=15)


def test_probe_without_hits_finds_the_same_warnings():
    system = read_hytech_file(str(ROOT / "tests" / "data" / "sync_blocked.hy"))
    limits = Limits(max_states=60, timeout=None)
    full = Probe(system, limits).explore()
    quiet = Probe(system, limits).explore(hits=False)
    assert not quiet.hits and full.hits is not None
    assert _summary(quiet)[:5] == _summary(full)[:5]
