"""End-to-end: ``python -m gnc`` as a subprocess on every example and on hostile paths.

Each example goes through ``check --static``, ``compile --target ir`` and ``fmt --check``; the
JSON of ``check --format json`` has its documented shape; a missing file, a binary file and a
directory give a diagnostic (exit 2), never a traceback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
VALID = sorted((ROOT / "examples").glob("*.gn"))
JSON_KEYS = {"valid", "time_points", "groups", "state_variables", "diagnostics"}


def gnc(*argv: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT / "src") + os.pathsep + env.get("PYTHONPATH", "")
    return subprocess.run([sys.executable, "-m", "gnc", *argv], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=120)


def _no_traceback(proc: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in proc.stderr and "internal error" not in proc.stderr, proc.stderr


@pytest.mark.parametrize("path", VALID, ids=[p.stem for p in VALID])
def test_valid_example_end_to_end(path):
    rel = str(path.relative_to(ROOT))
    check = gnc("check", rel, "--static")
    assert check.returncode == 0, check.stderr
    assert check.stdout.startswith(f"{rel}: valid goal network")
    assert "time points, in order:" in check.stdout and "groups:" in check.stdout

    compiled = gnc("compile", rel, "--target", "ir")
    assert compiled.returncode == 0, compiled.stderr
    assert compiled.stdout.startswith(f"(goal-network {rel}")
    assert "(time-points" in compiled.stdout and "(groups" in compiled.stdout

    fmt = gnc("fmt", "--check", rel)
    assert fmt.returncode == 0, fmt.stderr


def _assert_static_json(data: dict) -> None:
    assert set(data) >= JSON_KEYS and data["schema_version"] == 1
    assert data["valid"] is True and data["diagnostics"] == []
    assert data["state_variables"]["position"] == "controllable"
    assert set(data["state_variables"].values()) <= {"controllable", "uncontrollable", "dependent"}
    assert [tp["index"] for tp in data["time_points"]] == list(range(len(data["time_points"])))
    for group in data["groups"]:
        assert {"from", "to", "goals"} <= set(group)
        assert group["to"] == group["from"] + 1 and group["goals"]


def test_check_json_as_a_subprocess():
    proc = gnc("check", "examples/two_sites.gn", "--static", "--format", "json")
    assert proc.returncode == 0
    _assert_static_json(json.loads(proc.stdout))


@pytest.mark.parametrize("path", VALID, ids=[p.stem for p in VALID])
def test_check_json_shape_of_every_example(path, capsys, monkeypatch):
    from gnc.cli import main  # in-process: the subprocess path is covered above

    monkeypatch.chdir(ROOT)
    assert main(["check", str(path.relative_to(ROOT)), "--static", "--format", "json"]) == 0
    _assert_static_json(json.loads(capsys.readouterr().out))


def test_compile_writes_the_output_file(tmp_path):
    out = tmp_path / "two_sites.ir"
    proc = gnc("compile", "examples/two_sites.gn", "--target", "ir", "-o", str(out))
    assert proc.returncode == 0 and proc.stdout == ""
    assert out.read_text().startswith("(goal-network examples/two_sites.gn")


# A syntax error, a name error and a Section IV violation (every invalid example also runs
# in-process in test_invalid_examples.py).
E2E_INVALID = [ROOT / "examples" / "invalid" / f"{name}.gn"
               for name in ("syntax_missing_paren", "unknown_state_variable", "splitability")]


@pytest.mark.parametrize("path", E2E_INVALID, ids=[p.stem for p in E2E_INVALID])
def test_invalid_example_end_to_end(path, tmp_path):
    rel = str(path.relative_to(ROOT))
    check = gnc("check", rel, "--static")
    assert check.returncode == 2 and check.stdout == ""
    assert f"{rel}:" in check.stderr and "error[GN" in check.stderr
    _no_traceback(check)
    out = tmp_path / "x.ir"
    compiled = gnc("compile", rel, "--target", "ir", "-o", str(out))
    assert compiled.returncode == 2 and not out.exists()  # no partial output on failure
    _no_traceback(compiled)


def test_fmt_check_reports_a_file_not_in_canonical_layout(tmp_path):
    path = tmp_path / "messy.gn"
    path.write_text("use rover\nsite c1 = (6,0)\ngoal   G : achieve position at c1\n")
    proc = gnc("fmt", "--check", str(path))
    assert proc.returncode == 1 and "not in canonical layout" in proc.stderr
    assert gnc("fmt", "-i", str(path)).returncode == 0
    assert gnc("fmt", "--check", str(path)).returncode == 0
    assert path.read_text() == "use rover\n\nsite c1 = (6, 0)\n\ngoal G : achieve position at c1\n"


HOSTILE = [("check", kind) for kind in ("missing", "binary", "directory", "empty")] + [
    ("compile", "missing"), ("compile", "directory"), ("fmt", "binary"), ("fmt", "directory")]
COMMANDS = {"check": ["check", "--static"], "compile": ["compile", "--target", "ir"], "fmt": ["fmt"]}


@pytest.mark.parametrize(("name", "kind"), HOSTILE, ids=[f"{n}-{k}" for n, k in HOSTILE])
def test_hostile_paths_give_a_diagnostic_not_a_traceback(name, kind, tmp_path):
    command = COMMANDS[name]
    if kind == "missing":
        target = tmp_path / "nope.gn"
    elif kind == "binary":
        target = tmp_path / "blob.gn"
        target.write_bytes(bytes(range(256)) * 4)
    elif kind == "empty":
        target = tmp_path / "empty.gn"
        target.write_text("")
    else:
        target = tmp_path / "folder.gn"
        target.mkdir()
    proc = gnc(command[0], str(target), *command[1:])
    _no_traceback(proc)
    if kind == "empty":
        assert proc.returncode in (0, 2), proc.stderr
        return
    assert proc.returncode == 2, proc.stderr
    assert "error[GN9" in proc.stderr and "cannot read" in proc.stderr


def test_usage_errors_exit_2():
    assert gnc("compile", "examples/two_sites.gn").returncode == 2  # --target is required
    assert gnc("frobnicate").returncode == 2
    assert gnc("check", "examples/two_sites.gn", "--static", "--format", "yaml").returncode == 2
    assert gnc("--help").returncode == 0
