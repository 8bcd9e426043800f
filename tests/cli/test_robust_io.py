"""Inputs gnc must survive and outputs a user can rely on, driven through the CLI entry point.

* no internal error on any input: huge literals, deep goal trees and expressions, names that are
  HyTech/PHAVer keywords or differ only in case, special files, Ctrl-C at any moment;
* no input text can inject code into an emitted target; files are written atomically with the
  user's umask or the old mode, through symbolic links, never into a missing folder or onto the
  input; diagnostics escape control characters; one rule for line breaks (comments keep any
  other separator); CRLF and a byte-order mark;
* ``-`` is standard input; ``fmt`` takes several files.
"""

from __future__ import annotations

import ast
import io
import os
import re
import signal
import stat
import subprocess
import sys
import time
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[2]
TWO_SITES = ROOT / "examples" / "two_sites.gn"
WATER = ROOT / "examples" / "hytech" / "water_level.hy"

KEYWORD_MISSION = """\
# Names that are HyTech / PHAVer keywords, and levels that differ only in case.
type Lvl = levels END < End < wait < Wait < loc
type Pose = vector(x, y)

state goto : controllable Pose
    speed in [1/10, 1]
    initially (0, 0)
state var : uncontrollable Lvl initially loc

site c1 = (6, 0)
site p1 = (6, 4)

goal automaton : maintain goto on route
    elaborates synclabs then reachable
goal synclabs : achieve goto at c1 within 0.5
    during var >= wait
goal reachable : achieve goto at p1 within 0.5
    during var >= Wait

verify
    param is_empty, print
    var degrades loc -> Wait at trace >= is_empty,
        Wait -> wait at trace >= print,
        dtrace in [0, 1],
        trace = 1 initially
"""


def _stdin(monkeypatch, data: bytes) -> None:
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data), encoding="utf-8"))


def _clean(run) -> None:
    assert "Traceback" not in run.err and "internal error" not in run.err, run.err


# ---- item 4: numbers ---------------------------------------------------------------------------


@pytest.mark.parametrize("literal,code", [("1" + "0" * 5000, "GN006"), ("1e999999999", "GN006"),
                                          ("0." + "0" * 4999 + "1", "GN006"), ("2e-1001", "GN006")])
@pytest.mark.parametrize("command", [["fmt"], ["check", "--static"], ["compile", "-t", "hytech"]])
def test_absurd_literals_are_a_diagnostic_in_every_command(gnc, tmp_path, literal, code, command):
    path = tmp_path / "n.gn"
    path.write_text(f"use rover\nconst big = {literal}\ngoal G : achieve position where x <= big\n")
    run = gnc(*command, str(path))
    assert run.status == 2
    assert f"n.gn:2:13: error[{code}]" in run.err
    _clean(run)


def test_a_module_name_no_file_system_can_hold_is_a_module_not_found(gnc, tmp_path):
    # looking up r111...1.gn (5000 characters) raised ENAMETOOLONG: an internal error, found by
    # the byte-mutation fuzzer
    path = tmp_path / "m.gn"
    path.write_text("use r" + "1" * 5000 + "\ngoal G : achieve position\n")
    run = gnc("check", "--static", str(path))
    assert run.status == 2
    assert "m.gn:1:5: error[GN101]: module 'r111" in run.err
    _clean(run)


def test_literals_at_the_limits_are_exact(gnc, tmp_path):
    from gnc.parser.literals import MAX_DIGITS, MAX_EXPONENT, exact_number

    assert exact_number("1" * MAX_DIGITS) == int("1" * MAX_DIGITS)
    assert exact_number(f"2.5e-{MAX_EXPONENT}") == Fraction(25, 10 ** (MAX_EXPONENT + 1))
    assert exact_number("007.50e+01") == 75
    path = tmp_path / "ok.gn"
    path.write_text(f"use rover\nconst k = 1e{MAX_EXPONENT} / 1e{MAX_EXPONENT}\n"
                    "goal G : achieve position where x <= k\n")
    assert gnc("check", "--static", str(path)).status == 0


def test_folded_constants_beyond_the_bound_are_a_diagnostic(gnc, tmp_path):
    path = tmp_path / "m.gn"
    path.write_text("use rover\nconst a = " + " * ".join(["1e1000"] * 6) + "\n"
                    "goal G : achieve position where x <= 1e1000 * 1e1000 * 1e1000 * 1e1000 * 1e1000 * x\n")
    run = gnc("compile", "-t", "ir", str(path))
    assert run.status == 2 and run.err.count("error[GN007]") == 2 and "GN120" not in run.err
    _clean(run)


def test_hytech_literals_are_bounded_too(gnc, tmp_path):
    path = tmp_path / "n.hy"
    text = WATER.read_text().replace("final_reg := y < 1", "final_reg := y < 1" + "0" * 5000)
    path.write_text(text)
    run = gnc("check", str(path))
    assert run.status == 2 and "error[HY005]" in run.err
    _clean(run)


# ---- item 4: nesting -----------------------------------------------------------------------------


def _chain(n: int, clause: str = "elaborates") -> str:
    lines = ["use rover"]
    for i in range(n):
        lines.append(f"goal G{i} : achieve position where x <= 5" + (f"\n    {clause} G{i + 1}" if i + 1 < n else ""))
    return "\n".join(lines) + "\n"


def test_goal_trees_deeper_than_the_limit_are_a_diagnostic(gnc, tmp_path):
    from gnc.pipeline import MAX_GOAL_DEPTH

    path = tmp_path / "deep.gn"
    path.write_text(_chain(MAX_GOAL_DEPTH + 1))
    run = gnc("compile", "-t", "hytech", str(path))
    assert run.status == 2 and f"error[GN008]: goal 'G{MAX_GOAL_DEPTH}' is nested" in run.err
    _clean(run)


@pytest.mark.slow
def test_a_goal_tree_at_the_limit_goes_through_every_pass(gnc, tmp_path):
    from gnc.pipeline import MAX_GOAL_DEPTH

    path = tmp_path / "deep.gn"
    path.write_text(_chain(MAX_GOAL_DEPTH, "tactic"))
    run = gnc("compile", "-t", "hytech", str(path))  # parse, resolve, schedule, checks, lowering, writer
    assert run.status == 0, run.err


DEEP_BODIES = {"parens": lambda n: "(" * n + "x" + ")" * n + " >= 0", "sum": lambda n: " + ".join(["x"] * n) + " >= 0",
               "not": lambda n: "~" * n + "x >= 0", "and": lambda n: " & ".join(["x >= 0"] * n)}


@pytest.mark.parametrize("shape", sorted(DEEP_BODIES))
def test_deep_hytech_expressions_are_read_or_refused_with_a_span(gnc, tmp_path, shape):
    from gnc.parser.hytech import MAX_NESTING

    small = 200 if shape == "and" else 1500  # (1500 conjuncts would cost the checker seconds)
    for n, accepted in ((small, True), (MAX_NESTING + 100, shape == "parens")):  # parentheses add no depth
        path = tmp_path / "deep.hy"
        body = DEEP_BODIES[shape](n)
        path.write_text(WATER.read_text().replace("final_reg := y < 1 | y > 12;", f"final_reg := y < 1 | {body};"))
        run = gnc("check", "--timeout", "20", str(path))
        _clean(run)
        if accepted:
            assert run.status == 1, run.err  # x >= 0 holds at once: unsafe
        else:
            assert run.status == 2 and "deep.hy:34:" in run.err and "error[HY004]" in run.err
            assert "HY111" not in run.err


# ---- item 4: names -------------------------------------------------------------------------------


def test_keyword_and_case_clashing_names_are_mangled_and_read_back(gnc, tmp_path):
    from gnc.backends.names import is_reserved
    from gnc.parser.hytech import read_hytech

    src = tmp_path / "keywords.gn"
    src.write_text(KEYWORD_MISSION)
    verdict = gnc("check", str(src))
    assert verdict.status == 0, verdict.err
    out = tmp_path / "k.hy"
    assert gnc("compile", "-t", "hytech", str(src), "-o", str(out)).status == 0
    text = out.read_text()
    assert "-- renamed: automaton var -> var_" in text and "label wait -> wait_2" in text
    system = read_hytech(text, "k.hy")
    names = ([v.name for v in system.variables] + [a.name for a in system.automata]
             + [l for a in system.automata for l in a.synclabs]
             + [loc.name for a in system.automata for loc in a.locations])
    assert not [n for n in names if is_reserved(n)]
    again = gnc("check", str(out))
    assert again.status == verdict.status and "safe" in again.out
    phaver = gnc("compile", "-t", "phaver", str(src))
    assert phaver.status == 0 and "automaton var_" in phaver.out and "goto wait_2;" in phaver.out


def test_the_keyword_list_covers_gncs_own_hytech_grammar():
    from gnc.backends.names import HYTECH_KEYWORDS
    from gnc.parser.hytech import _parser

    words = {t.pattern.value.lower() for t in _parser().terminals
             if t.pattern.type == "str" and re.fullmatch(r"[A-Za-z_]+", t.pattern.value)}
    words |= {"forward", "backward", "non_parameters", "locations", "variables"}  # regex terminals
    assert words <= HYTECH_KEYWORDS, words - HYTECH_KEYWORDS


HOSTILE_NAMES = st.sampled_from(["var", "loc", "wait", "goto", "automaton", "synclabs", "initially", "true",
                                 "False", "and", "or", "end", "End", "when", "while", "do", "sync", "in",
                                 "reach", "print", "is_empty", "contr_var", "input_var", "parameter",
                                 "gnc_store", "gnc_tau1", "x", "X", "a", "A", "var_", "loc_", "Var"])


@st.composite
def hostile_systems(draw):
    from gnc.ir.automaton import (Automaton, Constraint, LinExpr, Location, Region, RegionDisjunct, Reset,
                                  System, Transition, Variable)

    var_names = draw(st.lists(HOSTILE_NAMES, min_size=1, max_size=4, unique=True))
    variables = tuple(Variable(n, draw(st.sampled_from(["analog", "clock", "discrete"]))) for n in var_names)
    labels = draw(st.lists(HOSTILE_NAMES, max_size=2, unique=True))
    automata = []
    for name in draw(st.lists(HOSTILE_NAMES, min_size=1, max_size=2, unique=True)):
        locs = draw(st.lists(HOSTILE_NAMES, min_size=1, max_size=3, unique=True))
        locations = []
        for loc in locs:
            v = draw(st.sampled_from(var_names))
            guard = (Constraint(LinExpr.of({v: 1}, draw(st.integers(-3, 3))), draw(st.sampled_from(["<=", ">="]))),)
            transitions = (Transition(draw(st.sampled_from(locs)), guard, draw(st.sampled_from([None] + labels)),
                                      (Reset(v, LinExpr.of({}, 1)),) if draw(st.booleans()) else ()),)
            locations.append(Location(loc, (Constraint(LinExpr.of({v: 1}, -5), "<="),), (), transitions))
        automata.append(Automaton(name, tuple(labels), tuple(locations), locs[0], ()))
    initial = Region((RegionDisjunct(tuple((a.name, a.initial_location) for a in automata),
                                     (Constraint(LinExpr.of({var_names[0]: 1}), "="),)),))
    unsafe = Region((RegionDisjunct(((automata[0].name, automata[0].locations[-1].name),), ()),))
    return System(variables, tuple(automata), initial, unsafe)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(hostile_systems())
def test_hytech_text_with_hostile_names_reads_back_as_the_renamed_system(system):
    from gnc.backends.hytech_writer import write_hytech
    from gnc.backends.names import is_reserved, safe_system
    from gnc.backends.phaver import Unsupported, to_phaver
    from gnc.parser.hytech import read_hytech

    renamed, renaming = safe_system(system)
    assert read_hytech(write_hytech(system), "w.hy") == renamed
    for table in [renaming.variables, renaming.automata, renaming.labels, *renaming.locations.values()]:
        new = list(table.values())
        assert not [n for n in new if is_reserved(n)]
        assert len({n.lower() for n in new}) == len(new)  # unique up to case
    try:
        text, _ = to_phaver(system)
    except Unsupported:
        return
    body = "\n".join(l for l in text.splitlines() if not l.startswith("//"))
    for word in re.findall(r"(?:automaton|loc|goto|sync) ([A-Za-z_][A-Za-z0-9_]*)", body):
        assert not is_reserved(word) or word.startswith("gnc_"), word


# ---- item 4: special files, internal errors ------------------------------------------------------


@pytest.mark.parametrize("command", [["check"], ["check", "--static"], ["compile", "-t", "ir"], ["fmt"]])
def test_devices_fifos_and_directories_are_refused_at_once(gnc, tmp_path, command):
    fifo = tmp_path / "pipe.gn"
    os.mkfifo(fifo)
    for path, why in (("/dev/zero", "not a regular file"), (str(fifo), "not a regular file"),
                      (str(tmp_path), "it is a directory")):
        run = gnc(*command, path)
        assert run.status == 2 and "error[GN901]" in run.err and why in run.err, run.err


def test_a_hytech_fifo_is_refused_too(gnc, tmp_path):
    fifo = tmp_path / "pipe.hy"
    os.mkfifo(fifo)
    run = gnc("check", str(fifo))
    assert run.status == 2 and "not a regular file" in run.err


def test_the_internal_error_message_is_one_line_and_a_hint(monkeypatch, capsys):
    from gnc import cli

    def boom(args):
        raise RuntimeError("first line\nsecond line\x1b[31m")

    monkeypatch.setattr(cli, "_resolve", lambda ref: boom)
    assert cli.main(["fmt", "x.gn"]) == 70
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2
    assert lines[0] == "gnc: internal error: RuntimeError: first line second line\\x1b[31m"
    assert "report" in lines[1]


def test_an_interrupt_wrapped_by_another_exception_is_still_an_interrupt(monkeypatch, capsys):
    from gnc import cli

    def wrapped(args):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise RuntimeError("Error calling __set_name__") from exc

    monkeypatch.setattr(cli, "_resolve", lambda ref: wrapped)
    assert cli.main(["fmt", "x.gn"]) == 130
    assert capsys.readouterr().err == "gnc: interrupted\n"


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="needs /proc to know the program has started")
@pytest.mark.parametrize("delay", [0.0, 0.03, 0.15, 0.6])
def test_sigint_at_any_moment_exits_130_without_a_traceback(delay):
    """Ctrl-C to the whole process group, at several moments after gnc's code started (the program
    has imported gnc.cli when the ``_json`` extension is mapped): importing the parsers, lowering,
    inside pplpy (whose cysignals replaces Python's SIGINT handler)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    proc = subprocess.Popen([sys.executable, "-m", "gnc", "check", "examples/multi_fault.gn"], cwd=ROOT, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        deadline = time.monotonic() + 30
        while not _loaded(proc.pid, "_json") and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
        time.sleep(delay)
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if proc.returncode != 130:  # the program finished before the signal (a fast machine)
        assert proc.returncode in (0, 1, 3), err
    else:
        assert err == "gnc: interrupted\n"


def test_sigint_while_gnc_starts_exits_130():
    """Before any command runs (gnc.entry has just installed its handler): exit at once."""
    code = ("import gnc.entry, os, signal, time; os.kill(os.getpid(), signal.SIGINT); time.sleep(5); "
            "print('not interrupted')")
    proc = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(ROOT / "src")),
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 130 and proc.stderr == "gnc: interrupted\n" and proc.stdout == ""


# ---- item 5: no injection into any target --------------------------------------------------------

EVIL_PY = 'x"""; __import__("os").system("touch PWNED"); """'


def test_python_target_embeds_a_hostile_file_name_as_text(gnc, tmp_path, monkeypatch):
    src = tmp_path / f"{EVIL_PY}.gn"
    src.write_text(TWO_SITES.read_text())
    out = tmp_path / "mission.py"
    assert gnc("compile", "-t", "python", str(src), "-o", str(out)).status == 0
    tree = ast.parse(out.read_text())
    docstring = ast.get_docstring(tree)
    assert EVIL_PY in docstring  # the name is in the text, as text
    calls = [n for n in tree.body if isinstance(n, ast.Expr) and not isinstance(n.value, ast.Constant)]
    assert calls == []  # nothing but the docstring is a bare expression at module level
    monkeypatch.chdir(tmp_path)
    import runpy

    namespace = runpy.run_path(str(out), run_name="not_main")
    assert not (tmp_path / "PWNED").exists()
    assert namespace["MAIN"] == f"{EVIL_PY}.gn"


EVIL_LINE = "x\nautomaton evil\nend\n"


@pytest.mark.parametrize("target,comment", [("hytech", "--"), ("phaver", "//"), ("dot", "//")])
def test_a_newline_in_a_file_name_cannot_start_a_line_of_the_target(gnc, tmp_path, target, comment):
    src = tmp_path / f"{EVIL_LINE}.gn"
    src.write_text(TWO_SITES.read_text())
    run = gnc("compile", "-t", target, str(src))
    assert run.status == 0
    assert "automaton evil" not in run.out.splitlines()
    assert "\\x0aautomaton evil\\x0aend" in run.out
    if target == "hytech":
        from gnc.parser.hytech import read_hytech

        assert [a.name for a in read_hytech(run.out, "w.hy").automata] == ["goals", "system_health"]


def test_dot_quotes_a_hostile_file_name(gnc, tmp_path):
    src = tmp_path / 'a" -> "b"; x [label="pwned'
    src.mkdir()
    path = src / "m.gn"
    path.write_text(TWO_SITES.read_text())
    run = gnc("compile", "-t", "dot", str(path))
    assert run.status == 0
    header = next(l for l in run.out.splitlines() if l.startswith("digraph "))
    assert re.fullmatch(r'digraph "(?:[^"\\]|\\.)*" \{', header), header


# ---- item 5: writing files -----------------------------------------------------------------------


def test_new_files_get_the_umask_and_rewritten_files_keep_their_mode(gnc, tmp_path):
    old = os.umask(0o027)
    try:
        out = tmp_path / "new.hy"
        assert gnc("compile", "-t", "hytech", str(TWO_SITES), "-o", str(out)).status == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o640
        out.chmod(0o604)
        assert gnc("compile", "-t", "ir", str(TWO_SITES), "-o", str(out)).status == 0
        assert stat.S_IMODE(out.stat().st_mode) == 0o604 and out.read_text().startswith("(goal-network")
        src = tmp_path / "m.gn"
        src.write_text("use   rover\n")
        src.chmod(0o600)
        assert gnc("fmt", "-i", str(src)).status == 0
        assert src.read_text() == "use rover\n" and stat.S_IMODE(src.stat().st_mode) == 0o600
        assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary left
    finally:
        os.umask(old)


def test_fmt_in_place_on_a_symlink_formats_the_target(gnc, tmp_path):
    target = tmp_path / "real.gn"
    target.write_text("use   rover\n")
    link = tmp_path / "link.gn"
    link.symlink_to(target)
    assert gnc("fmt", "-i", str(link)).status == 0
    assert link.is_symlink() and target.read_text() == "use rover\n"


def test_output_onto_the_input_a_directory_or_a_missing_folder_is_a_usage_error(gnc, tmp_path):
    src = tmp_path / "m.gn"
    src.write_text(TWO_SITES.read_text())
    before = src.read_text()
    for out, why in ((src, "it is the input file"), (tmp_path, "it is a directory"),
                     (tmp_path / "missing" / "x.hy", "does not exist")):
        run = gnc("compile", "-t", "ir", str(src), "-o", str(out))
        assert run.status == 2 and "error[GN903]" in run.err and why in run.err, run.err
    assert src.read_text() == before and not (tmp_path / "missing").exists()
    stdlib_user = tmp_path / "rover.gn"  # a module the program uses
    stdlib_user.write_text(src.read_text(encoding="utf-8").split("use rover")[0] + (ROOT / "src/gnc/stdlib/rover.gn").read_text())
    run = gnc("compile", "-t", "ir", str(src), "-o", str(stdlib_user))
    assert run.status == 2 and "the program reads it" in run.err


# ---- item 5: diagnostics and line breaks ---------------------------------------------------------


def test_control_characters_in_diagnostics_are_escaped(gnc, tmp_path):
    path = tmp_path / "bad\x1b[2J.gn"
    path.write_text("use rover # \x1b[31mred\x07\ngoal G : achieve position where x <= $\n")
    run = gnc("check", "--static", str(path))
    assert run.status == 2
    assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", run.err), repr(run.err)
    assert "bad\\x1b[2J.gn:2:" in run.err


SEPARATORS = ["\u2028", "\u2029", "\f", "\v", "\x85", "\x1c", "\r"]


@pytest.mark.parametrize("sep", SEPARATORS, ids=[f"U+{ord(s):04X}" for s in SEPARATORS])
def test_comments_keep_any_separator_and_lines_stay_counted(gnc, tmp_path, sep):
    path = tmp_path / "c.gn"
    path.write_text(f"use rover\n# before{sep}after\ngoal G : achieve position where x <= 5 # tail{sep}end\n",
                    newline="")
    run = gnc("fmt", str(path))
    assert run.status == 0
    assert f"# before{sep}after" in run.out and f"# tail{sep}end" in run.out
    again = tmp_path / "again.gn"
    again.write_text(run.out, newline="")
    assert gnc("fmt", "--check", str(again)).status == 0  # idempotent
    bad = tmp_path / "bad.gn"
    bad.write_text(f"use rover\n# x{sep}y\ngoal G : achieve positon where x <= 5\n", newline="")
    assert "bad.gn:3:" in gnc("check", "--static", str(bad)).err  # lines end at LF only


def test_crlf_is_reported_by_fmt_check_and_normalised_by_fmt_i(gnc, tmp_path):
    path = tmp_path / "crlf.gn"
    path.write_bytes(b"use rover\r\n\r\ngoal G : achieve position where x <= 5 # t\r\n")
    assert gnc("check", "--static", str(path)).status == 0
    run = gnc("fmt", "--check", str(path))
    assert run.status == 1 and "CRLF line endings" in run.err
    assert gnc("fmt", "-i", str(path)).status == 0
    assert b"\r" not in path.read_bytes() and gnc("fmt", "--check", str(path)).status == 0


def test_a_byte_order_mark_is_accepted(gnc, tmp_path):
    path = tmp_path / "bom.gn"
    path.write_bytes(b"\xef\xbb\xbf" + TWO_SITES.read_bytes())
    assert gnc("check", "--static", str(path)).status == 0
    run = gnc("fmt", "--check", str(path))
    assert run.status == 1 and "byte-order mark" in run.err
    hy = tmp_path / "bom.hy"
    hy.write_bytes(b"\xef\xbb\xbf" + WATER.read_bytes().replace(b"\n", b"\r\n"))
    assert gnc("check", str(hy)).status == 0


# ---- item 6: standard input, several files ------------------------------------------------------


def test_dash_reads_the_source_from_stdin_for_check_compile_and_fmt(gnc, monkeypatch):
    source = TWO_SITES.read_bytes()
    _stdin(monkeypatch, source)
    run = gnc("check", "--static", "-")
    assert run.status == 0 and run.out.startswith("<stdin>: valid goal network")
    _stdin(monkeypatch, source)
    assert gnc("compile", "-t", "hytech", "-").out.startswith("-- <stdin>: goal network lowered")
    _stdin(monkeypatch, source)
    python = gnc("compile", "-t", "python", "-")
    assert python.status == 0 and "MAIN = '<stdin>'" in python.out
    _stdin(monkeypatch, source)
    assert gnc("fmt", "-").out == gnc("fmt", str(TWO_SITES)).out
    _stdin(monkeypatch, WATER.read_bytes())
    hy = gnc("check", "-")
    assert hy.status == 0 and hy.out.startswith("<stdin>: safe")
    _stdin(monkeypatch, b"use rover\ngoal G : achieve positon at (1, 2)\n")
    bad = gnc("check", "--static", "-")
    assert bad.status == 2 and "<stdin>:2:" in bad.err and " 2 | goal G" in bad.err
    assert gnc("fmt", "-i", "-").status == 2


def test_fmt_handles_several_files(gnc, tmp_path):
    good, messy, broken = tmp_path / "good.gn", tmp_path / "messy.gn", tmp_path / "broken.gn"
    good.write_text("use rover\n")
    messy.write_text("use    rover\n")
    broken.write_text("goal :\n")
    run = gnc("fmt", "--check", str(good), str(messy))
    assert run.status == 1 and "messy.gn: not in canonical layout" in run.err and "good.gn" not in run.err
    run = gnc("fmt", "-i", str(messy), str(broken), str(good))
    assert run.status == 2 and "broken.gn:1:" in run.err
    assert messy.read_text() == "use rover\n"
    assert gnc("fmt", str(good), str(messy)).out == "use rover\nuse rover\n"


def _gn_keywords() -> set[str]:
    from gnc.parser.goalnet import _parser

    return {t.pattern.value for t in _parser().terminals
            if t.pattern.type == "str" and re.fullmatch(r"[A-Za-z_]+", t.pattern.value)}


GN_SAFE_HOSTILE = [n for n in ["var", "loc", "wait", "Wait", "WAIT", "goto", "automaton", "synclabs", "sync", "when",
                               "while", "do", "False", "false", "True", "or_", "reach", "reachable", "print", "prints",
                               "is_empty", "contr_var", "input_var", "parameter", "analog", "clock", "region",
                               "gnc_store", "gnc_tau1", "goals", "Success", "Safing", "x", "X", "y"]]


@st.composite
def hostile_missions(draw):
    pool = [n for n in GN_SAFE_HOSTILE if n not in _gn_keywords() and n not in ("x", "y")]
    picked = draw(st.permutations(pool))  # every name distinct; levels may differ only in case
    levels, goals = picked[:3], picked[3:6]
    var, clock, p1, p2 = [n for n in picked[6:] if n.lower() not in {m.lower() for m in picked[:6]}][:4]
    return f"""\
type Lvl = levels {levels[0]} < {levels[1]} < {levels[2]}
type Pose = vector(x, y)
state pos : controllable Pose
    speed in [1/10, 1]
    initially (0, 0)
state {var} : uncontrollable Lvl initially {levels[2]}
goal {goals[0]} : maintain pos on route
    elaborates {goals[1]} then {goals[2]}
goal {goals[1]} : achieve pos at (6, 0) within 0.5
    during {var} >= {levels[1]}
goal {goals[2]} : achieve pos at (6, 4) within 0.5
    during {var} >= {draw(st.sampled_from(levels[1:]))}
verify
    param {p1}, {p2}
    {var} degrades {levels[2]} -> {levels[1]} at {clock} >= {p1},
        {levels[1]} -> {levels[0]} at {clock} >= {p2},
        d{clock} in [0, 1],
        {clock} = 1 initially
"""


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                 HealthCheck.too_slow])
@given(text=hostile_missions())
def test_missions_with_hostile_names_compile_to_hytech_that_reads_back_with_the_same_verdict(text, tmp_path_factory):
    from gnc.cli import main

    folder = tmp_path_factory.mktemp("hostile")
    src, out = folder / "m.gn", folder / "m.hy"
    src.write_text(text)

    def status(*argv):
        buf = io.StringIO()
        with __import__("contextlib").redirect_stdout(buf), __import__("contextlib").redirect_stderr(io.StringIO()):
            return main(list(argv)), buf.getvalue()

    verdict, _ = status("check", str(src), "--engine", "fixpoint")
    assert verdict in (0, 1), text
    assert status("compile", "-t", "hytech", str(src), "-o", str(out))[0] == 0
    again, _ = status("check", str(out), "--engine", "fixpoint")
    assert again == verdict
    assert status("compile", "-t", "phaver", str(src))[0] in (0, 2)


def test_a_state_variable_named_like_the_goals_automaton(gnc, tmp_path):
    src = tmp_path / "g.gn"
    src.write_text(KEYWORD_MISSION.replace("var", "goals"))
    first = gnc("check", str(src))
    assert first.status == 0, first.err
    out = tmp_path / "g.hy"
    assert gnc("compile", "-t", "hytech", str(src), "-o", str(out)).status == 0
    assert "automaton goals_var" in out.read_text()
    assert gnc("check", str(out)).status == first.status
