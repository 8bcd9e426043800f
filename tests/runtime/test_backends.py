"""The numpy and numba filter banks fly the same missions; a numpy flight never loads numba."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gnc.pipeline import analyse_file
from gnc.runtime.driver import DriverConfig
from gnc.runtime.executive import ExecutiveConfig, prepare
from gnc.runtime.faults import parse_injection

ROOT = Path(__file__).resolve().parents[2]


def _summary(result) -> dict:
    data = result.summary()
    del data["wall_time"], data["real_time_factor"]
    return data


def _approx(data, rel: float):
    """``data`` with every float an approximate value (relative ``rel``, absolute ``rel / 100``)."""
    if isinstance(data, dict):
        return {k: _approx(v, rel) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [_approx(v, rel) for v in data]
    if isinstance(data, float):
        return pytest.approx(data, rel=rel, abs=rel / 100)
    return data


@pytest.mark.parametrize("mission, injections, seed", [
    ("two_sites.gn", ["gps_fail@t=15"], 3),
    ("two_sites_scan.gn", ["ladar_drift(0.02)@t=8"], 1),
])
def test_numpy_and_numba_banks_give_the_same_run(mission, injections, seed):
    pytest.importorskip("numba")
    m = prepare(analyse_file(ROOT / "examples" / mission))
    inj = [parse_injection(i) for i in injections]
    runs = {b: m.fly(inj, seed=seed, config=ExecutiveConfig(driver=DriverConfig(backend=b))) for b in ("numpy", "numba")}
    a, b = runs["numpy"].trace.columns, runs["numba"].trace.columns
    assert a.keys() == b.keys()
    if mission == "two_sites.gn":  # the same events and levels; the numbers to rounding
        assert _summary(runs["numpy"]) == _approx(_summary(runs["numba"]), 1e-6)
        for key in a:
            if a[key].dtype.kind == "i":
                np.testing.assert_array_equal(a[key], b[key], err_msg=key)
            else:
                np.testing.assert_allclose(a[key], b[key], rtol=1e-6, atol=1e-9, equal_nan=True, err_msg=key)
        return
    # Scan mode: a scan match that stops at its iteration cap without converging (IDC alternates
    # two correspondence rules) depends on its warm start, the filter's prediction, continuously
    # but not smoothly, and its residual sets the advertised R: rounding differences between the
    # backends grow (~1e-4 m in the states), and an event or an arrival may move by a step, after
    # which the paths differ by centimetres. The same outcome, the same faults detected, the same
    # final levels, the same path to a millimetre until the rover reaches c1 (x = 5.5).
    sa, sb = runs["numpy"].summary(), runs["numba"].summary()
    assert (sa["outcome"], sa["site"]) == (sb["outcome"], sb["site"])
    assert [f["detected"] for f in sa["faults"]] == [f["detected"] for f in sb["faults"]]
    assert sa["wrong_blame"] == sb["wrong_blame"]
    for key in a:
        if key.startswith("health_"):
            assert a[key][-1] == b[key][-1], key
    n = min(len(a["t"]), len(b["t"]))
    assert abs(len(a["t"]) - len(b["t"])) <= 5
    first_leg = (a["true_x"][:n] < 5.5) & (b["true_x"][:n] < 5.5) & (a["leg"][:n] == 0)
    assert first_leg.sum() > 50
    for key in ("true_x", "true_y", "est_x", "est_y"):
        np.testing.assert_allclose(a[key][:n][first_leg], b[key][:n][first_leg], atol=1e-3, err_msg=key)


@pytest.mark.parametrize("mission", ["two_sites.gn", "two_sites_scan.gn"])
def test_a_numpy_run_does_not_import_numba(mission):
    code = (
        "import sys\n"
        "from gnc.cli import main\n"
        f"code = main(['run', {str(ROOT / 'examples' / mission)!r}, '--format', 'json', '--max-time', '5'])\n"
        "assert code == 3, code\n"
        "assert 'numba' not in sys.modules, 'numba was imported'\n"
    )
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-2000:]


def test_backend_numba_without_numba_is_a_diagnostic(monkeypatch, capsys):
    from gnc.cli import main

    for mod in [m for m in sys.modules if m == "numba" or m.startswith("numba.")]:
        monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` now raises ImportError
    code = main(["run", str(ROOT / "examples" / "two_sites.gn"), "--backend", "numba"])
    err = capsys.readouterr().err
    assert code == 2, err
    assert "error[GN910]" in err and "gnc[fast]" in err and "Traceback" not in err


def test_without_numba_auto_flies_numpy(monkeypatch):
    from gnc.runtime.kalman import FilterBank

    import gnc.runtime

    monkeypatch.setitem(sys.modules, "numba", None)
    monkeypatch.delitem(sys.modules, "gnc.runtime._bank_numba", raising=False)
    monkeypatch.delattr(gnc.runtime, "_bank_numba", raising=False)  # a loaded submodule is a package attribute
    bank = FilterBank([("gps", "position")], [0, 0, 0, 0, 0], np.eye(5), backend="auto")
    assert bank.backend == "numpy"


_NO_COMPILE_IN_LOOP = """
import sys
import gnc.runtime.loop as loop_module
from gnc.pipeline import analyse_file
from gnc.runtime.driver import DriverConfig
from gnc.runtime.executive import ExecutiveConfig, prepare
from gnc.runtime.faults import parse_injection

def signatures():
    from gnc.runtime import _bank_numba, _raycast_numba, _rover_numba, _scanmatch_numba
    out = {}
    for module in (_bank_numba, _raycast_numba, _rover_numba, _scanmatch_numba):
        for name, obj in vars(module).items():
            if hasattr(obj, "signatures") and hasattr(obj, "py_func"):
                out[module.__name__ + "." + name] = len(obj.signatures)
    return out

seen = []
run = loop_module.RoverLoop.run
def observed(self, flight):
    before = signatures()
    run(self, flight)
    seen.append((before, signatures()))
loop_module.RoverLoop.run = observed
for mission, used in ((sys.argv[1], "point_to_line"), (sys.argv[2], "idc")):
    m = prepare(analyse_file(mission))
    config = ExecutiveConfig(driver=DriverConfig(backend="numba"), max_time=6.0)
    m.fly([parse_injection("gps_noise(5)@t=2")], seed=0, config=config)
    before, after = seen.pop()
    assert before == after, (mission, before, after)
    assert before["gnc.runtime._scanmatch_numba." + used] >= 1 and before["gnc.runtime._bank_numba.update"] >= 1
"""


def test_a_numba_flight_compiles_nothing_inside_its_loop():
    """Every compiled kernel a numba flight calls is loaded (or compiled) by the loop's constructor,
    before the timed loop: no kernel gains a signature while the loop runs (map and scan LADAR, in
    a fresh process, so that nothing was loaded before the first flight)."""
    pytest.importorskip("numba")
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    out = subprocess.run([sys.executable, "-c", _NO_COMPILE_IN_LOOP, str(ROOT / "examples" / "two_sites.gn"),
                          str(ROOT / "examples" / "two_sites_scan.gn")], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-3000:]
