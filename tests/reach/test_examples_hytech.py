"""Every model in ``examples/hytech/`` gets the verdict its comment header documents.

The header of each model says ``-- EXPECTED: safe|unsafe`` (the literature's or the paper's
verdict), optionally ``-- EXPECTED-GNC: ...`` where gnc must answer otherwise for a documented
reason (forward reachability that cannot terminate: *inconclusive*), ``-- GNC-ARGS: ...`` (extra
command-line arguments, e.g. a lower state bound) and ``-- UNSAFE-PARAMETERS: ...`` (the unsafe
parameter region, a conjunction of chained linear relations).

End to end: ``python -m gnc check FILE`` exits 0 (safe), 1 (unsafe) or 3 (inconclusive).  Engine
level: the fixpoint engine gets the same verdict, and its unsafe parameter region equals the
documented one (as polyhedra, exactly).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = sorted((ROOT / "examples" / "hytech").glob("*.hy"))
EXIT = {"safe": 0, "unsafe": 1, "inconclusive": 3}


def header(path: Path) -> dict[str, str]:
    """The ``-- KEY: value`` lines of the leading comment block."""
    out: dict[str, str] = {}
    for line in path.read_text(encoding="utf-8").splitlines():
        if not line.startswith("--"):
            break
        m = re.match(r"--\s*([A-Z][A-Z-]+):\s*(.*?)\s*$", line)
        if m:
            out[m.group(1)] = m.group(2)
    return out


def expected_gnc(path: Path) -> str:
    h = header(path)
    return h.get("EXPECTED-GNC", h["EXPECTED"])


def test_every_example_documents_its_verdict():
    assert len(EXAMPLES) >= 20
    for path in EXAMPLES:
        h = header(path)
        assert h.get("EXPECTED") in ("safe", "unsafe"), path.name
        text = path.read_text(encoding="utf-8")
        assert re.search(r"^-- .*\w", text), path.name  # the comment block says what it models


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_gnc_check_gives_the_documented_verdict(path: Path, capsys):
    """``gnc check FILE`` through the CLI's own entry point, in process (one interpreter, so the
    solver imports are paid once; the subprocess test below covers ``python -m gnc``)."""
    from gnc.cli import main

    args = shlex.split(header(path).get("GNC-ARGS", ""))
    status = main(["check", str(path), *args])
    out = capsys.readouterr()
    want = expected_gnc(path)
    assert status == EXIT[want], (
        f"{path.name}: expected {want} (exit {EXIT[want]}), got exit {status}\n"
        f"{out.out[-2000:]}\n{out.err[-2000:]}")


@pytest.mark.parametrize("name", ["fig8.hy", "fig8_m1_missing_fault_response.hy"])
def test_python_m_gnc_check_end_to_end(name: str):
    path = ROOT / "examples" / "hytech" / name
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    proc = subprocess.run([sys.executable, "-m", "gnc", "check", str(path)],
                          capture_output=True, text=True, env=env, timeout=120, cwd=ROOT)
    want = expected_gnc(path)
    assert proc.returncode == EXIT[want], (proc.stdout[-2000:], proc.stderr[-2000:])


# ---- the fixpoint engine on the same models --------------------------------------------------

_REL = re.compile(r"(<=|>=|<|>|=)")


def _linear(text: str, names: list[str]) -> tuple[dict[str, Fraction], Fraction]:
    """``5*alpha - 49/5`` as coefficients and a constant (a tiny parser for the headers)."""
    coeffs: dict[str, Fraction] = {}
    const = Fraction(0)
    for sign, term in re.findall(r"([+-]?)\s*([^+-]+)", text.replace(" ", "")):
        k = Fraction(-1 if sign == "-" else 1)
        m = re.fullmatch(r"(?:(\d+(?:/\d+)?)\*?)?([A-Za-z_]\w*)", term)
        if m:
            assert m.group(2) in names, m.group(2)
            coeffs[m.group(2)] = coeffs.get(m.group(2), Fraction(0)) + k * Fraction(m.group(1) or 1)
        else:
            const += k * Fraction(term)
    return coeffs, const


def documented_region(text: str, names: list[str]):
    """The header's conjunction of chained relations as an NNC polyhedron over ``names``."""
    from gnc.backends.reach.polyhedra import polyhedron, ppl_constraint

    index = {n: i for i, n in enumerate(names)}
    cons = []
    for part in text.split("&"):
        pieces = _REL.split(part.strip())
        for i in range(1, len(pieces) - 1, 2):
            (lc, lk), (rc, rk) = _linear(pieces[i - 1], names), _linear(pieces[i + 1], names)
            coeffs = {index[n]: lc.get(n, Fraction(0)) - rc.get(n, Fraction(0)) for n in set(lc) | set(rc)}
            cons.append(ppl_constraint(coeffs, lk - rk, pieces[i]))
    return polyhedron(len(names), cons)


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_fixpoint_engine_gives_the_documented_verdict(path: Path):
    pytest.importorskip("ppl")
    from gnc.backends.reach import fixpoint
    from gnc.backends.reach.polyhedra import constraints_to_ppl, polyhedron
    from gnc.backends.reach.replay import replay
    from gnc.parser.hytech import read_hytech_file

    system = read_hytech_file(str(path))
    h = header(path)
    bound = 300 if "GNC-ARGS" in h else 20_000
    res = fixpoint.check(system, max_states=bound, timeout=60)
    assert res.verdict == expected_gnc(path), (res.verdict, res.reason)
    if res.verdict == "unsafe":
        assert replay(system, res.counterexample) == []
    if "UNSAFE-PARAMETERS" in h:
        params = list(system.parameters)
        want = documented_region(h["UNSAFE-PARAMETERS"], params)
        index = {n: i for i, n in enumerate(params)}
        pieces = [polyhedron(len(params), constraints_to_ppl(conj, index)) for conj in res.unsafe_parameters]
        assert len(pieces) == 1, res.unsafe_parameters
        assert pieces[0].contains(want) and want.contains(pieces[0]), (h["UNSAFE-PARAMETERS"], res.unsafe_parameters)
    elif system.parameters and res.verdict == "safe":
        assert res.unsafe_parameters == ()
