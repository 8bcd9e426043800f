"""``--engine auto`` on acyclic products: the path count that sends many interleavings to the fixpoint."""

from __future__ import annotations

import sys
from pathlib import Path

from hypothesis import HealthCheck, given, settings

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
from automata_gen import small_systems  # noqa: E402

from gnc.backends.reach.paths import MANY_PATHS, path_count  # noqa: E402
from gnc.backends.reach.product import Product, is_cyclic  # noqa: E402
from gnc.parser.hytech import read_hytech  # noqa: E402


def _enumerate(system, cap: int) -> int:
    """Paths by explicit enumeration (the definition path_count computes by dynamic programming)."""
    product = Product(system)
    count = 0
    stack = [t for d in system.initial.disjuncts for t in product.initial_tuples(d.locations)]
    while stack and count < cap:
        locs = stack.pop()
        count += 1
        stack.extend(m.target for m in product.moves(locs)[0] if not m.is_identity_on(locs))
    return min(count, cap)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_systems(acyclic=True))
def test_the_count_is_the_number_of_paths(system):
    if is_cyclic(system):
        return  # the generator's acyclic option still allows self-loops that change a variable
    assert path_count(system, 500) == _enumerate(system, 500)


def test_the_chain_family_has_exponentially_many_paths():
    from bench_checker import chain

    counts = [path_count(read_hytech(chain(n), "chain.hy"), 10**9) for n in (1, 2, 3, 4)]
    assert counts == sorted(counts) and counts[3] > 2 * counts[2] > 4 * counts[1]
    assert path_count(read_hytech(chain(32), "chain.hy")) == MANY_PATHS  # saturated: the fixpoint decides
    fig8 = (Path(__file__).resolve().parents[2] / "examples" / "hytech" / "fig8.hy").read_text()
    assert path_count(read_hytech(fig8, "fig8.hy")) < MANY_PATHS  # the path engine keeps the small ones
