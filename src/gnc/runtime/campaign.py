"""Fault-injection campaigns: the paper's Section V.A matrix and the experiments built on it.

The matrix is the nominal run, then for every sensor of the mission and every fault mode
(``fail``, ``degrade``, or whatever :data:`gnc.runtime.types.FAULT_MODES` holds) ``n`` injection
times spread evenly over the nominal run's duration ``T``: ``t_k = T k / (n + 1)``, ``k = 1 .. n``
(rounded to 0.1 s), the paper's "five different time points during the task".  Every case is an
independent :meth:`gnc.runtime.executive.Mission.fly` (its own seed), so cases can run in any
order on any worker: a local process pool (:class:`Runner`) or a Dask cluster (``dask_address``;
``dask.distributed`` is imported only then).

A :class:`Case` is a list of injections and a seed; a :class:`Row` is its outcome, with the
detection latency of its first fault and the false alarms of the run.  The experiments that
generate cases (Monte Carlo seeds, fault combinations, fault-time sweeps) are in
:mod:`gnc.runtime.experiments`; the results store that keeps rows across interruptions is
:mod:`gnc.runtime.store`.

Workers die with their parent
-----------------------------
Local workers are forked processes that ignore SIGINT (the parent decides what an interrupt
means), ask the kernel to kill them when the parent dies (``prctl(PR_SET_PDEATHSIG, SIGKILL)``
on Linux) and, everywhere, poll the parent's pid twice a second: a campaign killed by any signal,
SIGKILL included, leaves no process behind.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import asdict, dataclass

from gnc.analysis.report import StaticReport
from gnc.runtime.faults import Injection
from gnc.runtime.types import FAULT_MODES

__all__ = [
    "PAPER_MODES",
    "Case",
    "Progress",
    "Row",
    "Runner",
    "campaign_cases",
    "case_key",
    "fault_modes",
    "injection_times",
    "parse_mode",
    "run_case",
    "run_cases",
]


@dataclass(frozen=True, slots=True)
class Case:
    """One run: no injection (``sensor`` None: nominal) or faults, and optionally its own seed.

    ``sensor``, ``mode`` and ``t`` are the first fault; ``more`` holds further faults (fault
    combinations); ``seed`` None means the campaign's seed.
    """

    sensor: str | None
    mode: str | None
    t: float | None
    more: tuple[Injection, ...] = ()
    seed: int | None = None
    severity: float | None = None

    @property
    def injections(self) -> tuple[Injection, ...]:
        first = () if self.sensor is None else (Injection(self.sensor, self.mode, self.t, self.severity),)
        return first + tuple(self.more)

    @classmethod
    def of(cls, injections: Sequence[Injection], seed: int | None = None) -> Case:
        """The case injecting ``injections`` (the first one is the case's ``sensor/mode/t``)."""
        if not injections:
            return cls(None, None, None, (), seed)
        first, *rest = injections
        return cls(first.sensor, first.mode, first.t, tuple(rest), seed, first.severity)

    @classmethod
    def fault(cls, sensor: str, spec: str, t: float, seed: int | None = None) -> Case:
        """One fault: ``spec`` is a mode with an optional severity, ``drift(0.02)`` (see :func:`parse_mode`)."""
        mode, severity = parse_mode(spec)
        return cls(sensor, mode, t, (), seed, severity)


def parse_mode(spec: str) -> tuple[str, float | None]:
    """``"drift(0.02)"`` -> ``("drift", 0.02)``, ``"fail"`` -> ``("fail", None)`` (the injection
    parser's own rules and diagnostics)."""
    from gnc.runtime.faults import parse_injection

    inj = parse_injection(f"s_{spec}@t=0")
    return inj.mode, inj.severity


def case_key(case: Case, seed: int) -> str:
    """A stable file-name-safe key of ``case`` flown with campaign seed ``seed``.

    Built from every field of every injection (so new fault parameters are keys too) and the
    effective seed.
    """
    data = {"injections": [jsonable(asdict(i)) for i in case.injections],
            "seed": seed if case.seed is None else case.seed}
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:20]


def jsonable(value):
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


@dataclass(frozen=True, slots=True)
class Row:
    """The outcome of one case (a row of the campaign table).

    ``t_detect`` is when the first injected sensor's estimated health first dropped below GOOD
    at or after its injection (None: never), ``latency`` is ``t_detect - t``; ``false_alarms``
    counts drops below GOOD of a sensor's estimated health while that sensor was not (yet)
    faulty.  ``injected_in`` is the location (configuration) the executive was in when the first
    fault was injected.  ``reached`` (scenario campaigns only) is when the run first entered the
    scenario's unsafe region (None: never, or no region).
    """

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
    seed: int = 0
    injections: tuple[str, ...] = ()
    t_detect: float | None = None
    latency: float | None = None
    false_alarms: int = 0
    injected_in: str | None = None
    reached: float | None = None

    @property
    def label(self) -> str:
        """The outcome class: ``completed at p1``, ``safed by GetToP1``, ``timeout``."""
        if self.outcome == "completed":
            return f"completed at {self.site}" if self.site else "completed"
        if self.outcome == "safed":
            return f"safed by {self.safed_by}" if self.safed_by else "safed"
        return self.outcome

    @property
    def phase_label(self) -> str:
        """:attr:`label` with the location of the first fault: ``safed by GetToP1, fault during
        GetToC1`` (a fault before the goal that safed started: its re-elaboration came too late)."""
        return self.label if self.injected_in is None else f"{self.label}, fault during {self.injected_in}"

    def to_json(self) -> dict:
        data = asdict(self)
        data["locations"] = list(self.locations)
        data["injections"] = list(self.injections)
        return data

    @classmethod
    def from_json(cls, data: dict) -> Row:
        names = {f.name for f in dataclasses.fields(cls)}
        data = {k: v for k, v in data.items() if k in names}
        data["locations"] = tuple(data.get("locations", ()))
        data["injections"] = tuple(data.get("injections", ()))
        return cls(**data)


#: The paper's matrix: the modes a campaign injects unless told otherwise (``--modes``).
PAPER_MODES: tuple[str, ...] = ("fail", "degrade")


def fault_modes() -> tuple[str, ...]:
    """Every fault mode the runtime knows: ``fail``, ``degrade`` first, then the others, sorted."""
    first = [m for m in PAPER_MODES if m in FAULT_MODES]
    return tuple(first + sorted(set(FAULT_MODES) - set(first)))


def injection_times(duration: float, n: int) -> tuple[float, ...]:
    """``n`` times spread over ``(0, duration)``: ``duration k / (n + 1)`` rounded to 0.1 s."""
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n!r}")
    if not duration > 0.0:
        raise ValueError(f"duration must be > 0 s, got {duration!r}")
    return tuple(round(duration * k / (n + 1), 1) for k in range(1, n + 1))


def campaign_cases(sensors: Sequence[str], times: Sequence[float], modes: Sequence[str] | None = None) -> list[Case]:
    """Every sensor x mode (default :data:`PAPER_MODES`; a mode may carry a severity,
    ``drift(0.05)``) x time."""
    modes = [m for m in PAPER_MODES if m in FAULT_MODES] if modes is None else list(modes)
    return [Case.fault(s, m, t) for s in sensors for m in modes for t in times]


# ---------------------------------------------------------------------------- one case


def row_of(case: Case, result, seed: int) -> Row:
    """The :class:`Row` of a finished :class:`~gnc.runtime.executive.RunResult`."""
    from gnc.runtime.executive import visited_locations

    t_detect, latency, false_alarms = detection(result, case.injections)
    injected_in = None
    if case.injections:
        before = [v for v in result.visits if v.t <= case.injections[0].t + 1e-9]
        injected_in = before[-1].name if before else None
    return Row(case.sensor, case.mode, case.t, result.outcome,
               result.site if result.outcome == "completed" else None, result.safed_by, result.t_fail,
               result.corridor_ok, tuple(visited_locations(result)), result.t_end, result.wall_time,
               seed, tuple(str(i) for i in case.injections), t_detect, latency, false_alarms, injected_in)


def detection(result, injections: Sequence[Injection]) -> tuple[float | None, float | None, int]:
    """``(t_detect, latency, false_alarms)`` of a run from its trace's ``health_<sensor>`` columns."""
    import numpy as np

    cols = result.trace.columns
    t = cols["t"]
    first_fault: dict[str, float] = {}
    for inj in injections:
        first_fault[inj.sensor] = min(first_fault.get(inj.sensor, math.inf), inj.t)
    t_detect = latency = None
    if injections:
        first = injections[0]
        col = cols.get(f"health_{first.sensor}")
        if col is not None:
            hit = np.flatnonzero((t >= first.t - 1e-9) & (col < 3))
            if hit.size:
                t_detect = float(t[hit[0]])
                latency = round(t_detect - first.t, 6)
    alarms = 0
    for sensor in result.trace.sensors:
        col = cols.get(f"health_{sensor}")
        if col is None or len(col) < 2:
            continue
        drops = np.flatnonzero((col[1:] < 3) & (col[:-1] >= 3)) + 1
        if col[0] < 3:
            drops = np.concatenate([[0], drops])
        alarms += int(np.count_nonzero(t[drops] < first_fault.get(sensor, math.inf) - 1e-9))
    return t_detect, latency, alarms


_MISSIONS: dict[int, object] = {}


def run_case(report: StaticReport, case: Case, seed: int = 0, max_time: float = 600.0,
             region: dict | None = None) -> Row:
    """Fly one case (a top-level function, so that worker processes can receive it).

    With ``region`` (a scenario's unsafe region), the row's ``reached`` says when the run entered it.
    """
    from gnc.runtime.executive import ExecutiveConfig, prepare

    mission = _MISSIONS.get(id(report))
    if mission is None or mission.report is not report:
        mission = _MISSIONS[id(report)] = prepare(report)
    seed = seed if case.seed is None else case.seed
    result = mission.fly(case.injections, seed=seed, config=ExecutiveConfig(max_time=max_time))
    row = row_of(case, result, seed)
    if region is not None:
        from gnc.runtime.scenario import reached_at

        row = dataclasses.replace(row, reached=reached_at(result, report.network, region))
    return row


# ---------------------------------------------------------------------------- workers


def _die_with_parent(parent: int) -> None:
    """In a worker: ignore SIGINT, and exit as soon as process ``parent`` is gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - no libc: the poll below still works
            pass
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)

    def poll() -> None:
        while True:
            time.sleep(0.5)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=poll, name="gnc-parent-watch", daemon=True).start()


_WORKER: dict[str, object] = {}


def _worker_init(parent: int, report: StaticReport, seed: int, max_time: float, region) -> None:
    _die_with_parent(parent)
    _WORKER.update(report=report, seed=seed, max_time=max_time, region=region)


def _worker_run(item: tuple[int, Case]) -> tuple[int, Row]:
    index, case = item
    return index, run_case(_WORKER["report"], case, _WORKER["seed"], _WORKER["max_time"], _WORKER["region"])


# ---------------------------------------------------------------------------- progress


class Progress:
    """A one-line progress bar on a stream: cases done, rate and ETA (silent unless a TTY).

    Parameters
    ----------
    stream : text stream, optional
        Standard error by default.
    enabled : bool, optional
        Default: ``stream.isatty()``.
    """

    def __init__(self, stream=None, enabled: bool | None = None, label: str = "campaign") -> None:
        self.stream = stream if stream is not None else sys.stderr
        try:
            tty = self.stream.isatty()
        except (AttributeError, ValueError):
            tty = False
        self.enabled = tty if enabled is None else enabled
        self.label = label
        self.total = 0
        self.done = 0
        self.cached = 0
        self.t0 = time.monotonic()
        self.fresh = 0
        self._last = 0.0
        self._shown = False

    def add(self, total: int, cached: int = 0) -> None:
        """Announce ``total`` more cases, ``cached`` of which are already done (resumed)."""
        self.total += total
        self.done += cached
        self.cached += cached
        self.show(force=True)

    def step(self, n: int = 1) -> None:
        self.done += n
        self.fresh += n
        self.show()

    def line(self) -> str:
        elapsed = time.monotonic() - self.t0
        rate = self.fresh / elapsed if elapsed > 0 else 0.0
        left = self.total - self.done
        eta = f"ETA {_clock(left / rate)}" if rate > 0 and left > 0 else ("done" if left <= 0 else "ETA -")
        width = 24
        filled = int(width * self.done / self.total) if self.total else width
        bar = "#" * filled + "." * (width - filled)
        cached = f", {self.cached} resumed" if self.cached else ""
        return f"{self.label}: [{bar}] {self.done}/{self.total} cases{cached}, {rate:.2f}/s, {eta}"

    def show(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < 0.2 and self.done < self.total:
            return
        self._last = now
        self.stream.write("\r" + self.line() + "\x1b[K")
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        if self.enabled and self._shown:
            self.show(force=True)
            self.stream.write("\n")
            self.stream.flush()
            self._shown = False


def _clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


# ---------------------------------------------------------------------------- the runner


class Runner:
    """Runs cases locally (a process pool) or on Dask, with an optional store and progress bar.

    Use as a context manager; :meth:`run` may be called several times (a sweep's rounds) and
    reuses the pool.  Rows already in ``store`` are not run again; every new row is put in the
    store the moment it arrives.

    Parameters
    ----------
    report : StaticReport
    seed : int
        The campaign seed (cases without their own seed use it).
    max_time : float
        Simulation budget of each run (s).
    workers : int, optional
        Local worker processes (default: the CPU count); ``1`` runs in this process.
    dask_address : str, optional
        A Dask scheduler address (``tcp://host:8786``), or a ``distributed.Client``-compatible
        cluster object (tests pass a ``LocalCluster``).
    store : gnc.runtime.store.Store, optional
    progress : Progress, optional
    region : dict, optional
        A scenario's unsafe region: every row says whether (when) its run entered it.
    """

    def __init__(self, report: StaticReport, seed: int = 0, max_time: float = 600.0, workers: int | None = None,
                 dask_address=None, store=None, progress: Progress | None = None, region: dict | None = None) -> None:
        self.report = report
        self.seed = seed
        self.max_time = max_time
        self.workers = workers if workers is not None else (os.cpu_count() or 1)
        self.dask_address = dask_address
        self.store = store
        self.progress = progress
        self.region = region
        self._pool = None
        self._client = None
        self.ran = 0

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(terminate=exc_type is not None)

    def close(self, terminate: bool = False) -> None:
        if self._pool is not None:
            if terminate:
                self._pool.terminate()
            else:
                self._pool.close()
            self._pool.join()
            self._pool = None
        if self._client is not None:
            self._scattered = None
            self._client.close()
            self._client = None
        if self.progress is not None:
            self.progress.close()

    def key(self, case: Case) -> str:
        return case_key(case, self.seed)

    def run(self, cases: Sequence[Case]) -> list[Row]:
        """Rows of ``cases``, in their order (cached rows from the store, the others flown)."""
        rows: list[Row | None] = [None] * len(cases)
        todo: list[tuple[int, Case]] = []
        pending: dict[str, list[int]] = {}
        for i, case in enumerate(cases):
            key = self.key(case)
            cached = self.store.get(key) if self.store is not None else None
            if cached is not None:
                rows[i] = cached
            elif key in pending:
                pending[key].append(i)
            else:
                pending[key] = [i]
                todo.append((i, case))
        if self.progress is not None:
            self.progress.add(len(todo) + sum(r is not None for r in rows), sum(r is not None for r in rows))
        for i, row in self._execute(todo):
            key = self.key(cases[i])
            if self.store is not None:
                self.store.put(key, cases[i], row)
            for j in pending[key]:
                rows[j] = row
            self.ran += 1
            if self.progress is not None:
                self.progress.step()
        return rows  # type: ignore[return-value]

    def _execute(self, todo: list[tuple[int, Case]]) -> Iterator[tuple[int, Row]]:
        if not todo:
            return
        if self.dask_address is not None:
            yield from self._execute_dask(todo)
        elif self.workers == 1 or len(todo) == 1:
            for i, case in todo:
                yield i, run_case(self.report, case, self.seed, self.max_time, self.region)
        else:
            yield from self._pool_of().imap_unordered(_worker_run, todo)

    def _pool_of(self):
        if self._pool is None:
            import multiprocessing

            method = "fork" if "fork" in multiprocessing.get_all_start_methods() else "spawn"
            ctx = multiprocessing.get_context(method)
            self._pool = ctx.Pool(self.workers, initializer=_worker_init,
                                  initargs=(os.getpid(), self.report, self.seed, self.max_time, self.region))
        return self._pool

    def _execute_dask(self, todo: list[tuple[int, Case]]) -> Iterator[tuple[int, Row]]:
        from dask.distributed import Client, as_completed

        if self._client is None:
            self._client = Client(self.dask_address)
            # Scattered once and kept: a second scatter of the same data gets the same key, and
            # releasing the first one would cancel the tasks that depend on it.
            self._scattered = self._client.scatter(self.report, broadcast=True)
        client = self._client
        report = self._scattered
        futures = {}
        for i, case in todo:
            fut = client.submit(run_case, report, case, self.seed, self.max_time, self.region, pure=False)
            futures[fut] = i
        try:
            for fut in as_completed(futures):
                yield futures[fut], fut.result()
        except BaseException:
            client.cancel(list(futures))
            raise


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
    with Runner(report, seed, max_time, workers, dask_address) as runner:
        return runner.run(cases)


def flatten(rows: Iterable[Row]) -> list[dict]:
    """Rows as flat records (lists joined: ``locations`` by `` > ``, ``injections`` by ``;``)."""
    out = []
    for r in rows:
        d = r.to_json()
        d["locations"] = " > ".join(r.locations)
        d["injections"] = ";".join(r.injections)
        d["label"] = r.label
        out.append(d)
    return out

