"""`gnc check` answers that never contradict themselves, one engine policy, bounds that mean one thing.

Every test drives the command line's entry point (:func:`gnc.cli.main`, or ``python -m gnc`` in a
subprocess where the process itself matters: a closed pipe).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from gnc.cli import main

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parents[1] / "data"
HY = ROOT / "examples" / "hytech"
SRC = ROOT / "src"


def check(capsys, *argv):
    code = main(["check", *map(str, argv)])
    out, err = capsys.readouterr()
    return code, out, err


def check_json(capsys, *argv):
    code, out, err = check(capsys, *argv, "--format", "json")
    return code, json.loads(out), err


# --- item 2: the same bounds for .gn and .hy; meaningless values are usage errors -------------------

BAD_BOUNDS = [("--max-states", "0"), ("--max-states", "-3"), ("--timeout", "0"), ("--timeout", "-1"),
              ("--timeout", "nan"), ("--timeout", "inf"), ("--timeout", "-inf")]


@pytest.mark.parametrize("flag,value", BAD_BOUNDS)
@pytest.mark.parametrize("path", [HY / "fig8.hy", ROOT / "examples" / "two_sites.gn"], ids=["hy", "gn"])
def test_meaningless_bounds_are_usage_errors_for_both_kinds(capsys, path, flag, value):
    code, out, err = check(capsys, path, f"{flag}={value}")
    assert code == 2, (out, err)
    assert "error[GN901]" in err and flag in err and "Traceback" not in err
    code, data, _ = check_json(capsys, path, f"{flag}={value}")
    assert code == 2 and data["valid"] is False and data["diagnostics"][0]["code"] == "GN901"


@pytest.mark.parametrize("flag", ["--max-states", "--timeout"])
@pytest.mark.parametrize("path", [HY / "fig8.hy", ROOT / "examples" / "two_sites.gn"], ids=["hy", "gn"])
def test_bounds_apply_to_static_too(capsys, path, flag):
    # --static takes the same flags (validated the same way), even if it explores nothing
    assert check(capsys, path, "--static", flag, "0")[0] == 2
    assert check(capsys, path, "--static", flag, "5")[0] == 0


def test_static_on_a_hytech_model_reads_and_validates_only(capsys):
    code, out, _ = check(capsys, HY / "fischer_param.hy", "--static")
    assert code == 0 and "valid HyTech model" in out and "safe" not in out.split("—")[0]
    code, data, _ = check_json(capsys, HY / "fischer_param.hy", "--static")
    assert code == 0 and data["mode"] == "static" and data["verdict"] is None
    assert set(data["parameters"]) == {"a", "b"}


def test_auto_decides_what_the_fixpoint_decides_on_a_cycle(capsys):
    # the path engine alone cannot end on a cyclic safe model; auto must not be inconclusive there
    code, out, _ = check(capsys, HY / "water_level.hy", "--engine", "paths", "--timeout", "1")
    assert code == 3
    code, out, _ = check(capsys, HY / "water_level.hy")
    assert code == 0 and "(fixpoint engine)" in out


def test_gn_and_hy_share_the_policy(capsys, tmp_path):
    # the lowered HyTech text of a mission gets the same verdict and engine as the mission itself
    hy = tmp_path / "two_sites.hy"
    assert main(["compile", str(ROOT / "examples" / "two_sites.gn"), "--target", "hytech", "-o", str(hy)]) == 0
    code_gn, gn, _ = check_json(capsys, ROOT / "examples" / "two_sites.gn")
    code_hy, hyd, _ = check_json(capsys, hy)
    assert code_gn == code_hy == 0
    assert gn["verdict"] == hyd["verdict"] == "safe"
    assert gn["stats"]["engine"] == hyd["stats"]["engine"]


# --- item 3: answers that never contradict themselves ----------------------------------------------

def test_a_region_cut_short_is_reported_incomplete(capsys):
    # the state bound stops the path engine after its first hits: unsafe, region incomplete
    path = HY / "water_level_param.hy"
    code, out, _ = check(capsys, path, "--engine", "paths", "--max-states", "5")
    assert code == 1
    line = next(l for l in out.splitlines() if "unsafe parameters:" in l)
    assert "none" not in line and "incomplete" in line
    code, data, _ = check_json(capsys, path, "--engine", "paths", "--max-states", "5")
    assert code == 1 and data["unsafe_parameters"] not in (None, "none")
    assert data["unsafe_parameters_complete"] is False


def test_an_unsafe_answer_with_an_empty_region_is_never_none():
    from gnc.commands.check_output import render_text
    from gnc.backends.reach.policy import consistent
    from gnc.backends.reach.result import CheckResult
    from gnc.parser.hytech import read_hytech_file

    system = read_hytech_file(HY / "water_level_param.hy")
    # what a region computation cut short before any projection looks like
    result = consistent(CheckResult("unsafe", unsafe_parameters=(), unsafe_parameters_complete=True))
    assert result.unsafe_parameters_complete is False
    text = render_text(system, result, "m.hy")
    assert "unsafe parameters: none" not in text and "not determined" in text
    assert result.to_json()["unsafe_parameters"] != "none"
    stopped = consistent(CheckResult("inconclusive", unsafe_parameters=(), reason="more than 4 symbolic states"))
    assert stopped.unsafe_parameters is None and "unsafe parameters" not in render_text(system, stopped, "m.hy")


PARAMETRIC = ["fischer_param.hy", "fig8_m2_relaxed_entry_guard.hy", "railroad_param.hy", "water_level_param.hy"]


@pytest.mark.parametrize("engine", ["paths", "fixpoint"])
@pytest.mark.parametrize("name", PARAMETRIC)
def test_unsafe_never_says_none_and_inconclusive_prints_no_region(capsys, name, engine):
    # a state bound small enough to stop most searches early: every verdict must stay coherent
    path = HY / name
    if True:
        code, out, _ = check(capsys, path, "--engine", engine, "--max-states", "4", "--timeout", "5")
        if code == 1:
            assert "unsafe parameters: none" not in out
        if code == 3:
            assert "unsafe parameters" not in out
        code, data, _ = check_json(capsys, path, "--engine", engine, "--max-states", "4", "--timeout", "5")
        if data["verdict"] == "unsafe":
            assert data["unsafe_parameters"] != "none"
        if data["verdict"] == "inconclusive":
            assert data["unsafe_parameters"] is None and data["counterexample"] is None


def test_engine_both_reports_both_engines_and_their_agreement(capsys):
    code, out, _ = check(capsys, HY / "fig8_m2_relaxed_entry_guard.hy", "--engine", "both")
    assert code == 1
    assert "paths engine: unsafe" in out and "fixpoint engine: unsafe" in out and "the engines agree" in out
    code, data, _ = check_json(capsys, HY / "fig8_m2_relaxed_entry_guard.hy", "--engine", "both")
    assert data["agree"] is True and [e["engine"] for e in data["engines"]] == ["paths", "fixpoint"]
    assert all(e["verdict"] == "unsafe" and e["stats"]["symbolic_states"] > 0 for e in data["engines"])


def test_engine_both_when_only_one_engine_answers(capsys):
    code, out, _ = check(capsys, HY / "water_level.hy", "--engine", "both", "--timeout", "3")
    assert code == 0
    assert "paths engine: inconclusive" in out and "fixpoint engine: safe" in out
    assert "only the fixpoint engine answered" in out


def test_engines_that_disagree_are_a_loud_internal_error(capsys, monkeypatch):
    from dataclasses import replace

    from gnc.backends.reach import fixpoint

    real = fixpoint.check

    def lying(system, **kw):
        return replace(real(system, **kw), verdict="safe", counterexample=None)

    monkeypatch.setattr(fixpoint, "check", lying)
    code, out, err = check(capsys, HY / "fischer_unsafe.hy", "--engine", "both")
    assert code == 70
    assert "DISAGREE" in out and "internal error" in err and "paths says unsafe, fixpoint says safe" in err
    code, data, _ = check_json(capsys, HY / "fischer_unsafe.hy", "--engine", "both")
    assert code == 70 and data["verdict"] == "engines-disagree" and data["agree"] is False


EMPTY_INIT = """var x: clock;
automaton A
synclabs: ;
initially L0 & x = 0;
loc L0: while x <= 1 wait {}
  when x >= 1 goto Bad;
loc Bad: while True wait {}
end
var init, bad: region;
init := loc[A] = L0 & INIT;
bad := loc[A] = Bad;
if empty(reach forward from init endreach & bad) then prints "safe"; endif;
"""


@pytest.mark.parametrize("init,code", [("x = 0 & x = 1", "HY210"), ("x = 5", "HY211")])
def test_a_safe_that_explores_nothing_is_an_error(capsys, tmp_path, init, code):
    path = tmp_path / "vacuous.hy"
    path.write_text(EMPTY_INIT.replace("INIT", init), encoding="utf-8")
    for engine in ("auto", "paths", "fixpoint", "both"):
        status, out, err = check(capsys, path, "--engine", engine)
        assert status == 2 and f"error[{code}]" in err and "safe" not in out, (engine, out, err)
    status, data, _ = check_json(capsys, path)
    assert status == 2 and data["valid"] is False and data["diagnostics"][0]["code"] == code


def test_a_model_without_unsafe_region_gets_a_warning(capsys, tmp_path):
    path = tmp_path / "empty.gn"
    path.write_text("", encoding="utf-8")
    status, out, err = check(capsys, path)
    assert status == 0 and "warning[HY212]" in err
    status, data, _ = check_json(capsys, path)
    assert any(w["code"] == "HY212" for w in data["warnings"])
    hy = tmp_path / "nobad.hy"
    hy.write_text(EMPTY_INIT.replace("INIT", "x = 0").replace("bad := loc[A] = Bad;", "bad := False;"),
                  encoding="utf-8")
    status, out, err = check(capsys, hy)
    assert status == 0 and "warning[HY212]" in err


def _gnc_piped_into_true(*argv) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(SRC))
    cmd = " ".join([f"'{sys.executable}'", "-m", "gnc", *(f"'{a}'" for a in argv)])
    return subprocess.run(["bash", "-c", f"set -o pipefail; {cmd} | true"], capture_output=True, text=True,
                          env=env, timeout=120, cwd=ROOT)


@pytest.mark.parametrize("name,status", [("fischer_unsafe.hy", 1), ("fischer_safe.hy", 0)])
def test_exit_status_survives_a_closed_stdout(name, status):
    proc = _gnc_piped_into_true("check", str(HY / name))
    assert proc.returncode == status, proc.stderr
    assert "Traceback" not in proc.stderr and "BrokenPipe" not in proc.stderr and "Exception ignored" not in proc.stderr


# --- item 4 (check's part of item 6): --static on several files ------------------------------------

def test_static_accepts_several_files(capsys):
    files = [ROOT / "examples" / "two_sites.gn", ROOT / "examples" / "sample_return.gn", HY / "fig8.hy"]
    code, out, _ = check(capsys, *files, "--static")
    assert code == 0
    assert "two_sites.gn: valid goal network" in out and "sample_return.gn: valid goal network" in out
    assert "fig8.hy: valid HyTech model" in out
    code, data, _ = check_json(capsys, *files, "--static")
    assert code == 0 and isinstance(data, list) and [d["file"] for d in data] == [str(f) for f in files]


def test_static_on_several_files_reports_every_invalid_one(capsys):
    bad = ROOT / "examples" / "invalid" / "unknown_goal.gn"
    files = [ROOT / "examples" / "two_sites.gn", bad, ROOT / "examples" / "invalid" / "splitability.gn"]
    code, out, err = check(capsys, *files, "--static")
    assert code == 2
    assert "two_sites.gn: valid goal network" in out
    assert "unknown_goal.gn" in err and "splitability.gn" in err
    code, data, _ = check_json(capsys, *files, "--static")
    assert code == 2 and [d["valid"] for d in data] == [True, False, False]


def test_several_files_need_static(capsys):
    code, _, err = check(capsys, HY / "fig8.hy", HY / "fischer_safe.hy")
    assert code == 2 and "error[GN901]" in err and "--static" in err


# --- item 2: --timeout bounds the whole command, whatever the input (a property) --------------------

sys.path.insert(0, str(Path(__file__).parent))  # automata_gen beside this file (importlib mode)
sys.path.insert(0, str(ROOT / "bench"))  # bench_checker's families
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@st.composite
def hard_models(draw):
    """A generated model that takes the engines longer than the limit: a long chain of checkpoints
    under degrading healths (bench_checker's families, random size) or a random small system."""
    import bench_checker as bc

    kind = draw(st.sampled_from(["chain", "mutant", "multi", "small", "mission"]))
    if kind == "chain":
        return "hy", bc.chain(draw(st.integers(8, 40)))
    if kind == "mutant":
        return "hy", bc.chain(draw(st.integers(8, 40)), mutant=True)
    if kind == "multi":
        return "hy", bc.multi(draw(st.integers(2, 5)), n=draw(st.integers(3, 8)))
    if kind == "mission":
        # a goal network of n checkpoints under three anytime faults (lowered on each check)
        n = draw(st.integers(2, 6))
        sites = "\n".join(f"site c{i} = ({4 * i}, {draw(st.integers(-2, 2))})" for i in range(1, n + 1))
        goals = "\n".join(f"goal G{i} : achieve position at c{i} within 0.5\n    during gps_health >= FAIR"
                          for i in range(1, n + 1))
        return "gn", f"""use rover
{sites}
goal Patrol : maintain position on route
    elaborates {' then '.join(f'G{i}' for i in range(1, n + 1))}
{goals}
verify
    gps_health degrades anytime
    ladar_health degrades anytime
    odometry_health degrades anytime
"""
    from automata_gen import small_systems

    from gnc.backends.hytech_writer import write_hytech

    return "hy", write_hytech(draw(small_systems()))


@pytest.fixture(scope="module")
def warm_imports(tmp_path_factory):
    """Pay the one-time imports (parsers, PPL, the engines' lazy modules) before the property
    measures: what it bounds is the command's work, not a first import in this worker."""
    fig8 = ROOT / "examples" / "hytech" / "fig8.hy"
    for engine in ("paths", "fixpoint", "both"):
        main(["check", str(fig8), "--engine", engine, "--format", "json"])
    main(["check", str(ROOT / "examples" / "two_sites.gn"), "--format", "json"])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                                  HealthCheck.too_slow])
@given(model=hard_models(), limit=st.sampled_from([0.05, 0.1, 0.2]),
       engine=st.sampled_from(["auto", "paths", "fixpoint", "both"]))
def test_timeout_bounds_the_whole_command(tmp_path_factory, capsys, warm_imports, model, limit, engine):
    import time

    suffix, text = model
    path = tmp_path_factory.mktemp("t") / f"model.{suffix}"
    path.write_text(text, encoding="utf-8")
    # processor time, which a loaded machine does not stretch (the wall clock is bench/bench_timeout.py's)
    t0 = time.process_time()
    code = main(["check", str(path), "--timeout", str(limit), "--engine", engine, "--format", "json"])
    elapsed = time.process_time() - t0
    out, err = capsys.readouterr()
    assert code in (0, 1, 2, 3), err
    if code != 2:
        data = json.loads(out)
        assert data["verdict"] in ("safe", "unsafe", "inconclusive")
    assert elapsed <= limit + 0.5, (elapsed, limit, engine, suffix)
    assert not math.isnan(elapsed)
