"""``gnc check --timeout T`` in wall-clock time: how late is the answer on models that take longer?

The unit tests (``tests/reach/test_check_trust.py``, ``tests/reach/test_timeout_bound.py``) bound
the *processor* time of a run by ``T + 0.5`` s, which a loaded machine does not change; this script
measures the *wall-clock* time, which only means something on a quiet machine.

Usage::

    PYTHONPATH=src python bench/bench_timeout.py            # limits 0.05, 0.1, 0.2, 0.5 s
    PYTHONPATH=src python bench/bench_timeout.py --repeat 5

Printed per run: model, engine, limit, exit status, wall and processor seconds, and the overrun
(wall - limit).  Exit 1 when some answer came more than 0.5 s after its limit (the ``--timeout``
contract of ``docs/cli.md``), else 0.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))

GRACE = 0.5


def models() -> list[tuple[str, Path]]:
    """The slow models: bench_checker's chain and multi families, a multi-fault mission."""
    import bench_checker as bc

    folder = Path(tempfile.mkdtemp(prefix="gnc-timeout-"))
    out = []
    for name, text in (("chain-40", bc.chain(40)), ("chain-40-mutant", bc.chain(40, mutant=True)),
                       ("multi-5", bc.multi(5, n=8))):
        path = folder / f"{name}.hy"
        path.write_text(text, encoding="utf-8")
        out.append((name, path))
    out.append(("multi_fault.gn", ROOT / "examples" / "multi_fault.gn"))
    return out


def run(path: Path, engine: str, limit: float) -> tuple[int, float, float]:
    from gnc.cli import main

    wall, cpu = time.monotonic(), time.process_time()
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(["check", str(path), "--timeout", str(limit), "--engine", engine, "--format", "json"])
    return code, time.monotonic() - wall, time.process_time() - cpu


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs per model, engine and limit")
    parser.add_argument("--limits", type=float, nargs="+", default=[0.05, 0.1, 0.2, 0.5])
    args = parser.parse_args(argv)
    late = 0
    print(f"{'model':<18} {'engine':<9} {'limit':>6} {'exit':>4} {'wall':>7} {'cpu':>7} {'overrun':>8}")
    for name, path in models():
        for engine in ("auto", "paths", "fixpoint", "both"):
            for limit in args.limits:
                for _ in range(args.repeat):
                    code, wall, cpu = run(path, engine, limit)
                    late += wall > limit + GRACE
                    print(f"{name:<18} {engine:<9} {limit:>6.2f} {code:>4} {wall:>7.3f} {cpu:>7.3f} "
                          f"{wall - limit:>+8.3f}" + ("  LATE" if wall > limit + GRACE else ""))
    print(f"{late} answer(s) more than {GRACE} s after the limit")
    return 1 if late else 0


if __name__ == "__main__":
    sys.exit(main())
