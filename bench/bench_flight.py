"""Speed of the flight loop and of ``gnc run``: real-time factor per component and per LADAR mode, start-up.

Run from the repository root::

    PYTHONPATH=src python bench/bench_flight.py [--repeats 5] [--startup-runs 5] [--no-cold]

It prints

1. the real-time factor (simulated seconds per wall-clock second of the flight loop, median over
   seeds) of ``examples/two_sites.gn`` (map-matching LADAR) and ``examples/two_sites_scan.gn``
   (scan-to-scan LADAR), for the numpy and the numba filter bank, against the target 1000x;
2. per component (exclusive time, from one instrumented flight: each component's wall time less
   the components it calls), its share of the loop and its own real-time factor (simulated
   seconds per second spent in it): the true rover, ray casting, scan matching, the other sensors,
   the bank's update and prediction, the health vote, the executive's step, the trace;
3. ``gnc run examples/two_sites.gn`` end to end as a subprocess (median of N runs), against the
   target 1 s, as a user gets it: the package copied as ``pip install .`` lays it out and
   byte-compiled (``compileall``; ``PYTHONDONTWRITEBYTECODE`` cleared for the children), run through
   its console entry point, and from the source tree for comparison; then where its time goes in
   one process (imports, parsing and analysis, mission preparation, the loop's one-time loading,
   the flight);
4. the cold case, per LADAR mode: the numba kernels compiled from an empty cache
   (``NUMBA_CACHE_DIR`` a fresh directory), then loaded from the cache just written: the one-time
   loading, the first flight's time in all and its loop's RTF (the compile is never inside the timed
   loop: the loop's constructor loads the kernels).

The machine is shared: compare ratios between rows, repeat, and read the load average printed
first.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

PAPER = ROOT / "examples" / "two_sites.gn"
SCAN = ROOT / "examples" / "two_sites_scan.gn"
TARGET_RTF = 1000.0
TARGET_STARTUP = 1.0  # s


def _mission(path: Path):
    from gnc.pipeline import analyse_file
    from gnc.runtime.executive import prepare

    return prepare(analyse_file(path))


def _config(backend: str):
    from gnc.runtime.driver import DriverConfig
    from gnc.runtime.executive import ExecutiveConfig

    return ExecutiveConfig(driver=DriverConfig(backend=backend))


def _rtf(mission, backend: str, repeats: int) -> tuple[float, float, float, float]:
    """Real-time factors over seeds 0..repeats-1: the median of the flight loop's wall time, the
    best of its CPU time (this process's, around ``RoverLoop.run``: the least disturbed by other
    load), the median of the CPU time of the whole flight (set-up and results included); the
    simulated time."""
    import gnc.runtime.loop as loop

    config = _config(backend)
    mission.fly(config=config)  # the process's first flight: imports, kernel loading
    spent: list[float] = []
    run = loop.RoverLoop.run

    def timed(self, flight):
        c0 = time.process_time()
        run(self, flight)
        spent.append(time.process_time() - c0)

    loop.RoverLoop.run = timed
    rtfs, loops, cpus, t_end = [], [], [], 0.0
    try:
        for seed in range(repeats):
            c0 = time.process_time()
            result = mission.fly(seed=seed, config=config)
            cpus.append(result.t_end / (time.process_time() - c0))
            loops.append(result.t_end / spent[-1])
            rtfs.append(result.real_time_factor)
            t_end = result.t_end
    finally:
        loop.RoverLoop.run = run
    return statistics.median(rtfs), max(loops), statistics.median(cpus), t_end


class _Components:
    """Exclusive wall time per component: a wrapped call's time less that of the wrapped calls inside it."""

    def __init__(self) -> None:
        self.time: dict[str, float] = defaultdict(float)
        self.calls: dict[str, int] = defaultdict(int)
        self._stack: list[float] = []  # inner time to subtract, per open call
        self._undo: list = []

    def wrap(self, owner, name: str, label: str) -> None:
        orig = getattr(owner, name)
        clock, stack, spent, calls = time.perf_counter, self._stack, self.time, self.calls

        def timed(*args, **kwargs):
            stack.append(0.0)
            t0 = clock()
            try:
                return orig(*args, **kwargs)
            finally:
                dt = clock() - t0
                inner = stack.pop()
                spent[label] += dt - inner
                calls[label] += 1
                if stack:
                    stack[-1] += dt

        setattr(owner, name, timed)
        self._undo.append((owner, name, orig))

    def restore(self) -> None:
        for owner, name, orig in reversed(self._undo):
            setattr(owner, name, orig)
        self._undo.clear()


def _component_table(mission, backend: str) -> None:
    import gnc.runtime.executive.flight as flight
    import gnc.runtime.loop as loop
    from gnc.runtime import health, kalman, rover, scanmatch, sensors, trace, world

    config = _config(backend)
    mission.fly(config=config)
    comp = _Components()
    comp.wrap(rover.Rover, "step", "true rover (integration, slip)")
    comp.wrap(world.World, "cast_fan", "LADAR ray casting")
    comp.wrap(sensors.Ladar, "measure", "LADAR scan matching and output")
    comp.wrap(sensors.DGPS, "measure", "DGPS and odometry outputs")
    comp.wrap(sensors.Odometry, "measure", "DGPS and odometry outputs")
    comp.wrap(kalman.FilterBank, "update", "bank update")
    comp.wrap(kalman.FilterBank, "predict", "bank prediction")
    comp.wrap(kalman.FilterBank, "set_control", "bank prediction")
    comp.wrap(health.HealthMonitor, "evaluate", "health vote and selection")
    comp.wrap(kalman.FilterBank, "select", "health vote and selection")
    for hook in ("instant", "measured", "voted", "control", "track", "done"):
        comp.wrap(flight._Flight, hook, "executive step")
    comp.wrap(flight._Flight, "record", "trace row")
    comp.wrap(trace.Recorder, "add", "trace row")
    comp.wrap(loop, "warm_start", "bank prediction")
    del scanmatch
    try:
        result = mission.fly(seed=0, config=config)
    finally:
        comp.restore()
    wall = result.wall_time
    known = sum(comp.time.values())
    comp.time["loop itself (scheduling, calls)"] = max(wall - known, 0.0)
    print(f"    instrumented loop: {wall * 1e3:.1f} ms for {result.t_end:.1f} s simulated "
          f"(RTF {result.t_end / wall:.0f}x with the instrumentation's overhead)")
    print(f"    {'component':<34} {'ms':>8} {'share':>6} {'us/call':>8} {'RTF alone':>10} {'/ target':>9}")
    for label, spent in sorted(comp.time.items(), key=lambda kv: -kv[1]):
        n = comp.calls.get(label, 0)
        per = f"{spent / n * 1e6:8.1f}" if n else f"{'':8}"
        rtf = result.t_end / spent if spent > 0 else float("inf")
        print(f"    {label:<34} {spent * 1e3:8.1f} {spent / wall:6.1%} {per} {rtf:9.0f}x {rtf / TARGET_RTF:9.2f}")


def _installed_copy() -> str:
    """The package as ``pip install .`` lays it out (``src/gnc``: pure Python, its grammars, standard
    library and templates inside), copied to a temporary directory and byte-compiled with
    ``compileall``: what a user's installed ``gnc`` imports. Returns the directory to put on ``sys.path``."""
    import compileall
    import shutil

    where = tempfile.mkdtemp(prefix="gnc-installed-")
    shutil.copytree(ROOT / "src" / "gnc", Path(where) / "gnc", ignore=shutil.ignore_patterns("__pycache__"))
    if not compileall.compile_dir(where, quiet=1):
        raise SystemExit("compileall failed on the installed copy")
    return where


def _env(path: str) -> dict:
    """The subprocesses' environment: ``path`` first on ``sys.path``, byte-code caching on (this
    environment may set ``PYTHONDONTWRITEBYTECODE``, which an installed package does not have: its
    modules are compiled at install time)."""
    env = dict(os.environ, PYTHONPATH=path)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _child_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


# the console script ``gnc`` (``gnc.entry:console``), as a user runs it
_CONSOLE = "import sys; from gnc.entry import console; sys.argv[0] = 'gnc'; console()"


def _startup(runs: int, installed: str) -> None:
    for label, path in (("installed copy, byte-compiled", installed), ("source tree (PYTHONPATH=src)", str(ROOT / "src"))):
        env = _env(path)
        command = [sys.executable, "-c", _CONSOLE, "run", str(PAPER)]
        subprocess.run(command, check=True, capture_output=True, env=env)  # warm: the OS cache, the LALR tables
        walls, cpus = [], []
        for _ in range(runs):
            t0, c0 = time.perf_counter(), _child_cpu()
            subprocess.run(command, check=True, capture_output=True, env=env)
            walls.append(time.perf_counter() - t0)
            cpus.append(_child_cpu() - c0)
        med, cpu = statistics.median(walls), statistics.median(cpus)
        print(f"  gnc run examples/two_sites.gn, {label}: median {med:.2f} s wall, {cpu:.2f} s CPU over {runs} "
              f"runs (wall min {min(walls):.2f}, max {max(walls):.2f}); target {TARGET_STARTUP:g} s: ratio "
              f"{med / TARGET_STARTUP:.2f} (wall), {cpu / TARGET_STARTUP:.2f} (CPU)")
    code = (
        "import time, sys\n"
        "t0 = time.perf_counter()\n"
        "import gnc.entry, gnc.cli, gnc.commands.run\n"
        "from gnc.parser.loader import load_file\n"
        "from gnc.pipeline import analyse\n"
        "from gnc.runtime.executive import prepare, ExecutiveConfig\n"
        "from gnc.runtime.driver import DriverConfig\n"
        "import gnc.runtime.loop as L\n"
        "t1 = time.perf_counter()\n"
        "report = analyse(load_file(sys.argv[1]))\n"
        "t2 = time.perf_counter()\n"
        "mission = prepare(report)\n"
        "t3 = time.perf_counter()\n"
        "spent = []\n"
        "orig = L.RoverLoop.warm_up\n"
        "def warm(self):\n"
        "    a = time.perf_counter(); orig(self); spent.append(time.perf_counter() - a)\n"
        "L.RoverLoop.warm_up = warm\n"
        "result = mission.fly(config=ExecutiveConfig(driver=DriverConfig(backend='numpy')))\n"
        "t4 = time.perf_counter()\n"
        "print(t1 - t0, t2 - t1, t3 - t2, spent[0], result.wall_time, t4 - t3 - spent[0] - result.wall_time)\n"
    )
    env = _env(installed)
    rows = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-c", code, str(PAPER)], check=True, capture_output=True, env=env,
                             text=True).stdout.split()
        total = time.perf_counter() - t0
        rows.append([float(v) for v in out] + [total])
    med = [statistics.median(col) for col in zip(*rows)]
    names = ["imports (cli, parser, pipeline, runtime)", "parse and analyse", "prepare the mission",
             "loop's one-time loading (numpy bank)", "flight loop", "flight set-up and results"]
    print("  where one `gnc run`'s time goes (installed copy; medians, wall, in one process; the interpreter's "
          "own start is the rest):")
    for name, value in zip(names, med):
        print(f"    {name:<42} {value:6.3f} s")
    print(f"    {'interpreter and everything (wall)':<42} {med[-1]:6.3f} s")


def _cold(installed: str) -> None:
    """The numba kernels from an empty cache (compiled: once per machine and numba version) and from
    the cache just written, per LADAR mode: the one-time loading in the loop's constructor, then the
    flight loop's real-time factor (wall), which the loading never enters."""
    code = (
        "import time, sys\n"
        "from gnc.pipeline import analyse_file\n"
        "from gnc.runtime.executive import prepare, ExecutiveConfig\n"
        "from gnc.runtime.driver import DriverConfig\n"
        "import gnc.runtime.loop as L\n"
        "m = prepare(analyse_file(sys.argv[1]))\n"
        "spent = []\n"
        "orig = L.RoverLoop.warm_up\n"
        "def warm(self):\n"
        "    a = time.perf_counter(); orig(self); spent.append(time.perf_counter() - a)\n"
        "L.RoverLoop.warm_up = warm\n"
        "t0 = time.perf_counter()\n"
        "r = m.fly(config=ExecutiveConfig(driver=DriverConfig(backend='numba')))\n"
        "t1 = time.perf_counter()\n"
        "r2 = m.fly(seed=1, config=ExecutiveConfig(driver=DriverConfig(backend='numba')))\n"
        "print(spent[0], r.real_time_factor, t1 - t0, r2.real_time_factor)\n"
    )
    env = _env(installed)
    for mission in (PAPER, SCAN):
        tmp = tempfile.mkdtemp(prefix="gnc-numba-")
        env["NUMBA_CACHE_DIR"] = tmp
        for label in ("cold (empty numba cache)", "warm (the cache just written)"):
            out = subprocess.run([sys.executable, "-c", code, str(mission)], check=True, capture_output=True,
                                 env=env, text=True).stdout.split()
            load, rtf, first, rtf2 = (float(v) for v in out)
            print(f"  {mission.name:<18} {label:<30} kernel loading {load:6.2f} s, first flight {first:5.2f} s in "
                  f"all, its loop at {rtf:5.0f}x; the next flight's loop {rtf2:5.0f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="seeds per real-time factor")
    parser.add_argument("--startup-runs", type=int, default=5, help="subprocess runs of gnc run")
    parser.add_argument("--no-cold", action="store_true", help="skip the cold numba cache case")
    args = parser.parse_args()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    try:
        import numba  # noqa: F401

        backends = ["numpy", "numba"]
    except ImportError:
        backends = ["numpy"]
    missions = {"map LADAR (two_sites.gn)": _mission(PAPER), "scan LADAR (two_sites_scan.gn)": _mission(SCAN)}
    print(f"1. flight loop, real-time factor (median of {args.repeats} seeds; target {TARGET_RTF:.0f}x)")
    for name, mission in missions.items():
        for backend in backends:
            rtf, loop_cpu, cpu, t_end = _rtf(mission, backend, args.repeats)
            print(f"  {name:<32} {backend:<6} loop {rtf:6.0f}x wall (median), {loop_cpu:6.0f}x CPU (best); "
                  f"whole flight {cpu:5.0f}x CPU ({t_end:.1f} s simulated; ratio to target: loop "
                  f"{rtf / TARGET_RTF:.2f} wall, {loop_cpu / TARGET_RTF:.2f} CPU)")
    print("2. per component (one instrumented flight, seed 0)")
    for name, mission in missions.items():
        for backend in backends:
            print(f"  {name}, {backend} bank")
            _component_table(mission, backend)
    installed = _installed_copy()
    print("3. start-up")
    _startup(args.startup_runs, installed)
    if not args.no_cold and "numba" in backends:
        print("4. numba kernels, cold and warm cache (installed copy)")
        _cold(installed)


if __name__ == "__main__":
    main()
