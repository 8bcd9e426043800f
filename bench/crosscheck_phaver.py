"""Cross-check gnc's verdicts against a PHAVer-family checker run locally, and compare times.

Usage::

    PYTHONPATH=src python bench/crosscheck_phaver.py --phaver /path/to/phaverlite [MODEL.hy ...]
    GNC_PHAVER=/path/to/phaverlite PYTHONPATH=src python bench/crosscheck_phaver.py

Without a binary (neither ``--phaver`` nor ``GNC_PHAVER``) the script prints that it is skipped
and exits 0: it never downloads anything.  Models default to ``examples/hytech/*.hy``.

Each model is read by gnc's HyTech reader, translated from the IR to PHAVer's language (below),
given to the binary (exact mode: no convex hull, no bounding boxes), and its answer to "is the
reachable part of the unsafe region empty?" compared with gnc's verdict.  Printed per model: the
documented verdict, gnc's (fixpoint engine and the whole ``gnc check`` command), PHAVer's, the
times and the ratio PHAVer time / gnc time.  Exit status 1 if two conclusive verdicts disagree.

The translation is :func:`gnc.backends.phaver.to_phaver` (also ``gnc compile --target phaver``);
its docstring says how HyTech's semantics map onto PHAVer's.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

from gnc.backends.phaver import Unsupported, to_phaver  # noqa: E402  (the translation lives in the package)
def run_phaver(binary: str, text: str, timeout: float) -> tuple[str, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.pha"
        path.write_text(text)
        t0 = time.perf_counter()
        try:
            proc = subprocess.run([binary, str(path)], capture_output=True, text=True, timeout=timeout, cwd=tmp)
        except subprocess.TimeoutExpired:
            return "timeout", time.perf_counter() - t0
        dt = time.perf_counter() - t0
    tail = proc.stdout.split("GNC-RESULT", 1)[-1] if "GNC-RESULT" in proc.stdout else ""
    if re.search(r"^\s*not empty", tail, re.M):
        return "unsafe", dt
    if re.search(r"^\s*empty", tail, re.M):
        return "safe", dt
    return f"error({proc.returncode})", dt


def _header(path: Path) -> dict[str, str]:
    out = {}
    for line in path.read_text().splitlines():
        if not line.startswith("--"):
            break
        m = re.match(r"--\s*([A-Z][A-Z-]+):\s*(.*?)\s*$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("models", nargs="*", help="HyTech models (default: examples/hytech/*.hy)")
    ap.add_argument("--phaver", default=os.environ.get("GNC_PHAVER"), help="a PHAVer-family binary (or GNC_PHAVER)")
    ap.add_argument("--timeout", type=float, default=60.0, help="seconds per PHAVer run")
    ap.add_argument("--max-states", type=int, default=20_000, help="gnc's symbolic-state bound")
    ap.add_argument("--no-cli", action="store_true", help="do not time the whole `gnc check` command")
    ap.add_argument("--emit", help="also write the PHAVer translations into this directory")
    args = ap.parse_args(argv)
    if not args.phaver:
        print("crosscheck_phaver: skipped (no PHAVer-family binary: pass --phaver PATH or set GNC_PHAVER)")
        return 0
    if not Path(args.phaver).is_file():
        print(f"crosscheck_phaver: skipped ({args.phaver} is not a file)")
        return 0
    sys.path.insert(0, str(ROOT / "src"))
    from gnc.backends.reach import fixpoint
    from gnc.parser.hytech import read_hytech_file

    models = [Path(m) for m in args.models] or sorted((ROOT / "examples" / "hytech").glob("*.hy"))
    print(f"{'model':42s} {'expected':9s} {'gnc':12s} {'phaver':9s} {'t_gnc_fix':>9s} {'t_gnc_cli':>9s} "
          f"{'t_phaver':>9s} {'phv/fix':>8s} {'phv/cli':>8s}")
    disagreements = 0
    for path in models:
        h = _header(path)
        system = read_hytech_file(str(path))
        bound = 300 if "GNC-ARGS" in h else args.max_states
        t0 = time.perf_counter()
        res = fixpoint.check(system, max_states=bound, timeout=args.timeout)
        t_fix = time.perf_counter() - t0
        t_cli = float("nan")
        if not args.no_cli:
            extra = h.get("GNC-ARGS", "").split()
            env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "gnc", "check", str(path), *extra], capture_output=True,
                           env=env, timeout=600)
            t_cli = time.perf_counter() - t0
        try:
            text, _ = to_phaver(system)
        except Unsupported as exc:
            print(f"{path.name:42s} {h.get('EXPECTED', '?'):9s} {res.verdict:12s} unsupported: {exc}")
            continue
        if args.emit:
            Path(args.emit).mkdir(parents=True, exist_ok=True)
            (Path(args.emit) / (path.stem + ".pha")).write_text(text)
        verdict, t_phv = run_phaver(args.phaver, text, args.timeout)
        if verdict in ("safe", "unsafe") and res.verdict in ("safe", "unsafe") and verdict != res.verdict:
            disagreements += 1
        print(f"{path.name:42s} {h.get('EXPECTED', '?'):9s} {res.verdict:12s} {verdict:9s} {t_fix:9.4f} "
              f"{t_cli:9.3f} {t_phv:9.4f} {t_phv / t_fix:8.2f} {t_phv / t_cli:8.3f}")
    print(f"disagreements: {disagreements}")
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
