"""gnc against a PHAVer-family checker (PHAVer, PHAVerLite) on the same models: times, ratios, growth.

Usage::

    PYTHONPATH=src python bench/bench_peer.py                        # gnc alone
    PYTHONPATH=src python bench/bench_peer.py --phaver /path/to/phaverlite
    GNC_PHAVER=/path/to/phaverlite PYTHONPATH=src python bench/bench_peer.py --quick
    PYTHONPATH=src python bench/bench_peer.py --families chain,fischer --sizes 2,4,8 --repeat 3

The binary is never downloaded and never required: without ``--phaver``/``GNC_PHAVER`` only gnc's
own figures are printed.  Models:

* the generated families of ``families.py`` (``chain`` up to N=256, ``fischer``, ``platoon``,
  ``ttes``), each safe and unsafe (``-u`` in the table);
* the shipped examples: ``examples/hytech/*.hy`` and ``examples/*.gn`` (``--no-examples`` skips them,
  ``--examples fig8,multi_fault`` keeps those whose name contains one of the words).

Per model, both tools run as a fresh process (start-up included, as a user sees it): gnc as
``python -m gnc check FILE`` (its default engine choice), the peer on gnc's PHAVer translation
(``gnc.backends.phaver.to_phaver``, exact analysis: no convex hull); the median of ``--repeat``
runs is printed (CPU seconds of the process by default, ``--clock wall`` for wall time), with gnc's verdict, the phase that answered (over-approximation or exact), the
peer's verdict, and the ratio gnc/peer.  Per family, the growth exponent ``k`` of ``t ~ N^k`` is
the least-squares slope of ``log t`` against ``log N`` (over the sizes that took at least 0.05 s).
A run over ``--timeout`` is reported as such and the family's larger sizes are skipped for that
tool.  The machine's load changes absolute times: compare ratios, and repeat.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from families import FAMILIES  # noqa: E402

SIZES = {"chain": [8, 16, 32, 64, 128, 256], "fischer": [2, 3, 4, 5, 6], "platoon": [1, 2, 3, 4],
         "ttes": [2, 3, 4, 5]}
QUICK = {"chain": [8, 16, 32], "fischer": [2, 3, 4], "platoon": [1, 2], "ttes": [2, 3]}


CLOCK = "cpu"  #: "cpu": the child's user + system time (robust to the machine's load); "wall"


def _child_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _median_run(cmd: list[str], timeout: float, repeat: int, cwd: str | None = None, env=None):
    times, out = [], None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), _child_cpu()
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=cwd, env=env)
        except subprocess.TimeoutExpired:
            return None, time.perf_counter() - t0
        times.append(_child_cpu() - c0 if CLOCK == "cpu" else time.perf_counter() - t0)
    return out, statistics.median(times)


def run_gnc(path: Path, timeout: float, repeat: int):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    cmd = [sys.executable, "-m", "gnc", "check", str(path), "--format", "json", "--timeout", str(timeout)]
    proc, dt = _median_run(cmd, timeout + 30, repeat, env=env)
    if proc is None:
        return "timeout", "-", dt
    try:
        data = json.loads(proc.stdout)
    except json.JSONDecodeError:
        return f"error({proc.returncode})", "-", dt
    stats = data.get("stats", {})
    phase = stats.get("phase") or stats.get("engine", "-")
    return data.get("verdict", "?"), phase, dt


def run_peer(binary: str, text: str, timeout: float, repeat: int):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.pha"
        path.write_text(text)
        proc, dt = _median_run([binary, str(path)], timeout, repeat, cwd=tmp)
    if proc is None:
        return "timeout", dt
    tail = proc.stdout.split("GNC-RESULT", 1)[-1] if "GNC-RESULT" in proc.stdout else ""
    lines = [ln.strip() for ln in tail.splitlines() if ln.strip()]
    if lines and lines[0].startswith("not empty"):
        return "unsafe", dt
    if lines and lines[0].startswith("empty"):
        return "safe", dt
    return f"error({proc.returncode})", dt


def phaver_text(path: Path) -> str | None:
    from gnc.backends.phaver import Unsupported, to_phaver

    if path.suffix == ".gn":
        from gnc.lowering.automata import lower
        from gnc.parser.loader import load_file
        from gnc.pipeline import analyse

        system = lower(analyse(load_file(str(path)))).system
    else:
        from gnc.parser.hytech import read_hytech_file

        system = read_hytech_file(str(path))
    try:
        return to_phaver(system)[0]
    except Unsupported:
        return None


def growth(points: list[tuple[int, float]]) -> str:
    pts = [(math.log(n), math.log(t)) for n, t in points if t >= 0.05 and n > 0]
    if len(pts) < 2:
        return "-"
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    den = sum((x - mx) ** 2 for x, _ in pts)
    if den == 0:
        return "-"
    return f"{sum((x - mx) * (y - my) for x, y in pts) / den:.2f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--phaver", default=os.environ.get("GNC_PHAVER"), help="a PHAVer-family binary (or GNC_PHAVER)")
    ap.add_argument("--families", default=",".join(FAMILIES), help="comma-separated: " + ",".join(FAMILIES))
    ap.add_argument("--sizes", help="comma-separated sizes for every family (default: per family)")
    ap.add_argument("--quick", action="store_true", help="small sizes only")
    ap.add_argument("--repeat", type=int, default=1, help="runs per model and tool (the median is printed)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per run")
    ap.add_argument("--no-examples", action="store_true", help="skip the shipped examples")
    ap.add_argument("--examples", help="comma-separated words: only the examples whose file name contains one")
    ap.add_argument("--safe-only", action="store_true", help="skip the unsafe variants")
    ap.add_argument("--emit", help="also write the generated .hy and .pha models into this directory")
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu",
                    help="cpu: each run's user + system time (default; stable on a loaded machine); wall")
    args = ap.parse_args(argv)
    global CLOCK
    CLOCK = args.clock
    peer = args.phaver if args.phaver and Path(args.phaver).is_file() else None
    if args.phaver and not peer:
        print(f"bench_peer: {args.phaver} is not a file; gnc's figures only")
    elif not peer:
        print("bench_peer: no PHAVer-family binary (--phaver PATH or GNC_PHAVER); gnc's figures only")

    if hasattr(os, "getloadavg"):
        print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; clock: {CLOCK}")
    header = f"{'model':34s} {'gnc':12s} {'phase':18s} {'t_gnc':>8s} {'peer':10s} {'t_peer':>8s} {'ratio':>7s}"
    print(header)
    rows: list[tuple[str, str, str, float, str, float]] = []
    series: dict[tuple[str, str], list[tuple[int, float]]] = {}
    disagreements = 0
    gave_up: set[tuple[str, str]] = set()
    work = Path(args.emit) if args.emit else Path(tempfile.mkdtemp(prefix="gnc-bench-peer-"))
    work.mkdir(parents=True, exist_ok=True)

    def measure(name: str, path: Path, key: tuple[str, str] | None, size: int | None):
        nonlocal disagreements
        text = phaver_text(path)
        verdict, phase, t_gnc = ("skipped", "-", float("nan"))
        if key is None or (key + ("gnc",)) not in gave_up:
            verdict, phase, t_gnc = run_gnc(path, args.timeout, args.repeat)
            if key is not None and (verdict == "timeout" or t_gnc > args.timeout):
                gave_up.add(key + ("gnc",))
        pv, t_peer = "-", float("nan")
        if peer and text is not None and (key is None or (key + ("peer",)) not in gave_up):
            (work / (path.stem + ".pha")).write_text(text)
            pv, t_peer = run_peer(peer, text, args.timeout, args.repeat)
            if key is not None and pv == "timeout":
                gave_up.add(key + ("peer",))
        elif peer and text is None:
            pv = "unsupported"
        if verdict in ("safe", "unsafe") and pv in ("safe", "unsafe") and verdict != pv:
            disagreements += 1
        ratio = t_gnc / t_peer if t_peer == t_peer and t_peer > 0 and t_gnc == t_gnc else float("nan")
        print(f"{name:34s} {verdict:12s} {phase:18s} {t_gnc:8.3f} {pv:10s} {t_peer:8.3f} {ratio:7.2f}", flush=True)
        rows.append((name, verdict, phase, t_gnc, pv, t_peer))
        if key is not None and size is not None:
            if verdict in ("safe", "unsafe"):
                series.setdefault(key + ("gnc",), []).append((size, t_gnc))
            if pv in ("safe", "unsafe"):
                series.setdefault(key + ("peer",), []).append((size, t_peer))

    for family in [f for f in args.families.split(",") if f]:
        make = FAMILIES[family]
        sizes = [int(s) for s in args.sizes.split(",")] if args.sizes else (QUICK if args.quick else SIZES)[family]
        for unsafe in ((False,) if args.safe_only else (False, True)):
            tag = family + ("-u" if unsafe else "")
            for n in sizes:
                path = work / f"{tag}_{n}.hy"
                path.write_text(make(n, unsafe=unsafe))
                measure(f"{tag} N={n}", path, (tag,), n)
    if not args.no_examples:
        words = [w for w in (args.examples or "").split(",") if w]
        for path in sorted((ROOT / "examples" / "hytech").glob("*.hy")) + sorted((ROOT / "examples").glob("*.gn")):
            if not words or any(w in path.name for w in words):
                measure(path.name, path, None, None)

    print()
    print(f"{'family':14s} {'gnc k':>7s} {'peer k':>7s}   (t ~ N^k, least squares over sizes with t >= 0.05 s)")
    for tag in sorted({k[0] for k in series}):
        print(f"{tag:14s} {growth(series.get((tag, 'gnc'), [])):>7s} {growth(series.get((tag, 'peer'), [])):>7s}")
    ratios = [g / p for _, v, _, g, pv, p in rows if v in ("safe", "unsafe") and pv in ("safe", "unsafe") and p > 0]
    if ratios:
        print(f"ratio gnc/peer: median {statistics.median(ratios):.2f}, geometric mean "
              f"{math.exp(sum(map(math.log, ratios)) / len(ratios)):.2f}, worst {max(ratios):.2f} over {len(ratios)} models")
    print(f"disagreements: {disagreements}")
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
