"""Fault-injection campaigns: the paper's Section V.A matrix, run in parallel.

The matrix is the nominal run, then for every sensor of the mission and every fault mode
(``fail``, ``degrade``) ``n`` injection times spread evenly over the nominal run's duration
``T``: ``t_k = T k / (n + 1)``, ``k = 1 .. n`` (rounded to 0.1 s), the paper's "five different time
points during the task".  Every case is an independent :meth:`gnc.runtime.executive.Mission.fly`
(same seed), so cases can run in any order on any worker: a local
:class:`concurrent.futures.ProcessPoolExecutor` by default, or a Dask cluster
(:func:`run_cases` with ``dask_address``; ``dask.distributed`` is imported only then).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass

from gnc.lowering.restrictions import StaticReport
from gnc.runtime.driver import Injection
from gnc.runtime.types import FAULT_MODES

__all__ = ["Case", "Row", "campaign_cases", "injection_times", "run_case", "run_cases"]


@dataclass(frozen=True, slots=True)
class Case:
    """One run of the matrix: no injection (``sensor`` None: nominal) or one fault."""

    sensor: str | None
    mode: str | None
    t: float | None

    @property
    def injections(self) -> tuple[Injection, ...]:
        return () if self.sensor is None else (Injection(self.sensor, self.mode, self.t),)


@dataclass(frozen=True, slots=True)
class Row:
    """The outcome of one case (a row of the campaign table)."""

    sensor: str | None
    mode: str | None
    t: float | None
    outcome: str
    site: str | None
    safed_by: str | None
    t_fail: float | None
    corridor_ok: bool
    locations: tuple[str, ...]
    t_end: float
    wall_time: float

    def to_json(self) -> dict:
        data = asdict(self)
        data["locations"] = list(self.locations)
        return data


def injection_times(duration: float, n: int) -> tuple[float, ...]:
    """``n`` times spread over ``(0, duration)``: ``duration k / (n + 1)`` rounded to 0.1 s."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    if not duration > 0.0:
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    return tuple(round(duration * k / (n + 1), 1) for k in range(1, n + 1))


def campaign_cases(sensors: Sequence[str], times: Sequence[float]) -> list[Case]:
    """Every sensor x mode (``fail``, then ``degrade``) x time."""
    modes = [m for m in ("fail", "degrade") if m in FAULT_MODES]
    return [Case(s, m, t) for s in sensors for m in modes for t in times]


def run_case(report: StaticReport, case: Case, seed: int = 0, max_time: float = 600.0) -> Row:
    """Fly one case (a top-level function, so that worker processes can receive it)."""
    from gnc.runtime.executive import ExecutiveConfig, prepare, visited_locations

    result = prepare(report).fly(case.injections, seed=seed, config=ExecutiveConfig(max_time=max_time))
    return Row(case.sensor, case.mode, case.t, result.outcome, result.site if result.outcome == "completed" else None,
               result.safed_by, result.t_fail, result.corridor_ok, tuple(visited_locations(result)),
               result.t_end, result.wall_time)


def run_cases(report: StaticReport, cases: Sequence[Case], seed: int = 0, max_time: float = 600.0,
              workers: int | None = None, dask_address: str | None = None) -> list[Row]:
    """Run ``cases`` in parallel; rows come back in the order of ``cases``.

    Parameters
    ----------
    workers : int, optional
        Local worker processes (default: the CPU count); ``1`` runs in this process.
    dask_address : str, optional
        A Dask scheduler (``tcp://host:8786``) to run on instead of local processes.
    """
    n = len(cases)
    if dask_address is not None:
        from dask.distributed import Client

        with Client(dask_address) as client:
            futures = client.map(run_case, [report] * n, list(cases), [seed] * n, [max_time] * n, pure=False)
            return list(client.gather(futures))
    if workers == 1 or n <= 1:
        return [run_case(report, c, seed, max_time) for c in cases]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(method)) as pool:
        return list(pool.map(run_case, [report] * n, cases, [seed] * n, [max_time] * n))
