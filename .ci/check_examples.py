"""Check every shipped example with an installed ``gnc`` and compare with the verdict it documents.

The expectations live in one place per language:

* ``examples/*.gn``: the table ``examples/expected.toml``, one ``[name]`` per mission with
  ``verdict = "safe"|"unsafe"|"inconclusive"``, optionally ``args = [...]`` (extra ``gnc check``
  arguments) and ``seconds = N`` (the time it must answer in);
* ``examples/hytech/*.hy``: each model's header, ``-- EXPECTED: safe|unsafe`` (the literature's
  verdict), where gnc must answer otherwise ``-- EXPECTED-GNC: ...``, with ``-- GNC-ARGS: ...``
  and ``-- GNC-SECONDS: N``.

Usage: ``python .ci/check_examples.py "GNC COMMAND"`` (e.g. ``.venv/bin/gnc``) (exit 0 when every example gets its
verdict within its time, else 1).  The tests read the same headers through :func:`expectations`.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXIT = {"safe": 0, "unsafe": 1, "inconclusive": 3}
DEFAULT_SECONDS = 60.0  #: an example without ``seconds`` must answer within this


@dataclass(frozen=True)
class Expectation:
    path: Path
    verdict: str  #: what ``gnc check`` must answer
    args: tuple[str, ...]  #: extra ``gnc check`` arguments
    seconds: float  #: the time it must answer in (wall clock, whole command)


def _header(path: Path, comment: str) -> dict[str, str]:
    out: dict[str, str] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith(comment):
            if line.strip():
                break
            continue
        m = re.match(re.escape(comment) + r"\s*([A-Za-z][A-Za-z-]+):\s*(.*?)\s*$", line)
        if m:
            out.setdefault(m.group(1).lower(), m.group(2))
    return out


def expectation(path: Path) -> Expectation:
    """The documented verdict of one example (``ValueError`` when it documents none)."""
    if path.suffix == ".gn":
        table = tomllib.loads((path.parent / "expected.toml").read_text(encoding="utf-8"))
        entry = table.get(path.stem, {})
        verdict = entry.get("verdict")
        if verdict not in EXIT:
            raise ValueError(f"{path}: no documented verdict in expected.toml (got {verdict!r})")
        return Expectation(path, verdict, tuple(entry.get("args", ())), float(entry.get("seconds", DEFAULT_SECONDS)))
    else:
        h = _header(path, "--")
        verdict = h.get("expected-gnc", h.get("expected"))
        args, seconds = h.get("gnc-args", ""), h.get("gnc-seconds")
    if verdict not in EXIT:
        raise ValueError(f"{path}: no documented verdict (got {verdict!r})")
    return Expectation(path, verdict, tuple(shlex.split(args)), float(seconds or DEFAULT_SECONDS))


def shipped_examples(root: Path = ROOT) -> list[Path]:
    return sorted((root / "examples").glob("*.gn")) + sorted((root / "examples" / "hytech").glob("*.hy"))


def expectations(root: Path = ROOT) -> list[Expectation]:
    return [expectation(p) for p in shipped_examples(root)]


def main(argv: list[str]) -> int:
    gnc = shlex.split(argv[1]) if len(argv) > 1 else ["gnc"]
    failures = 0
    total = time.monotonic()
    for exp in expectations():
        rel = exp.path.relative_to(ROOT)
        t0 = time.monotonic()
        try:
            proc = subprocess.run([*gnc, "check", str(rel), *exp.args], cwd=ROOT, capture_output=True,
                                  text=True, timeout=exp.seconds + 30)
            status, late = proc.returncode, False
        except subprocess.TimeoutExpired:
            proc, status, late = None, None, True
        took = time.monotonic() - t0
        ok = status == EXIT[exp.verdict] and took <= exp.seconds
        failures += not ok
        got = "timed out" if late else f"exit {status}"
        print(f"{'ok  ' if ok else 'FAIL'} {rel}: expected {exp.verdict} (exit {EXIT[exp.verdict]}), "
              f"{got}, {took:.1f} s (limit {exp.seconds:g} s)")
        if not ok and proc is not None:
            sys.stdout.write(proc.stdout[-3000:] + proc.stderr[-3000:] + "\n")
    n = len(expectations())
    print(f"examples: {n - failures} passed, {failures} failed ({time.monotonic() - total:.1f} s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
