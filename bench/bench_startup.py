"""Start-up of ``gnc check``: the median time of fresh processes, against the targets of the issue.

Usage::

    PYTHONPATH=src python bench/bench_startup.py              # 9 runs per command
    PYTHONPATH=src python bench/bench_startup.py --runs 21 --imports

Each command runs ``--runs`` times as a fresh ``python -m gnc`` process, measured the way a user
gets it: an installed package has its bytecode compiled (pip does it), so gnc's modules are
compiled first (``compileall`` into ``src/gnc/**/__pycache__``) and ``PYTHONDONTWRITEBYTECODE``
is removed from the children's environment (with it set and no bytecode, every start compiles
every module again: ``--no-bytecode`` measures that instead).  The LALR tables come from the
user cache after the first run, as they do for a user.  Printed per command: the median wall
time, the median CPU time of the process (user + system: on a loaded machine the wall time mostly
measures the other processes), the target, and the ratio CPU / target.  The baseline ``python -c
pass`` is the interpreter's own start, which no change to gnc can remove.  ``--imports`` adds
the ten slowest imports of one run (``python -X importtime``, self time).
"""

from __future__ import annotations

import argparse
import compileall
import os
import resource
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

COMMANDS = [
    ("python -c pass", [sys.executable, "-c", "pass"], None),
    ("gnc --version", [sys.executable, "-m", "gnc", "--version"], None),
    ("gnc check fig8.hy", [sys.executable, "-m", "gnc", "check", str(ROOT / "examples/hytech/fig8.hy")], 0.2),
    ("gnc check two_sites.gn", [sys.executable, "-m", "gnc", "check", str(ROOT / "examples/two_sites.gn")], 0.5),
]


def _child_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def measure(cmd: list[str], runs: int, env) -> tuple[float, float, int]:
    walls, cpus, code = [], [], 0
    for _ in range(runs):
        t0, c0 = time.perf_counter(), _child_cpu()
        code = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
        walls.append(time.perf_counter() - t0)
        cpus.append(_child_cpu() - c0)
    return statistics.median(walls), statistics.median(cpus), code


def slowest_imports(cmd: list[str], env, n: int = 10) -> list[tuple[int, str]]:
    proc = subprocess.run([cmd[0], "-X", "importtime"] + cmd[1:], env=env, capture_output=True, text=True)
    rows = []
    for line in proc.stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            self_us, _cum, name = line[len("import time:"):].split("|")
            if self_us.strip().isdigit():
                rows.append((int(self_us), name.strip()))
    return sorted(rows, reverse=True)[:n]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=9)
    ap.add_argument("--imports", action="store_true", help="also list the slowest imports of each gnc command")
    ap.add_argument("--no-bytecode", action="store_true",
                    help="measure without gnc's compiled bytecode (PYTHONDONTWRITEBYTECODE=1, __pycache__ removed)")
    args = ap.parse_args(argv)
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    package = ROOT / "src" / "gnc"
    if args.no_bytecode:
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        for cache in package.rglob("__pycache__"):
            shutil.rmtree(cache, ignore_errors=True)
        how = "without bytecode (every start compiles gnc's modules)"
    else:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        compileall.compile_dir(str(package), quiet=1)
        how = "with compiled bytecode, as installed"
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"{args.runs} runs per command, {how}; load average at start {load:.2f} on {os.cpu_count()} cores")
    print(f"{'command':26s} {'wall s':>8s} {'cpu s':>8s} {'target':>7s} {'cpu/target':>10s}  exit")
    for name, cmd, target in COMMANDS:
        wall, cpu, code = measure(cmd, args.runs, env)
        ratio = f"{cpu / target:10.2f}" if target else f"{'-':>10s}"
        print(f"{name:26s} {wall:8.3f} {cpu:8.3f} {target or float('nan'):7.2f} {ratio}  {code}", flush=True)
        if args.imports and target:
            for us, mod in slowest_imports(cmd, env):
                print(f"    {us / 1000:7.1f} ms  {mod}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
