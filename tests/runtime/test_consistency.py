"""Filter consistency on nominal runs: the 95% chi-square bounds of NEES and NIS over seeded runs.

The Monte-Carlo test of Bar-Shalom, Li and Kirubarajan (Sec. 5.4): over ``N`` independent seeded
runs, the average NEES at each trace row is chi-square(3 N) / N for a consistent filter, so it lies
inside the two-sided 95% interval at ~95% of the rows; likewise every sensor's NIS, averaged over
the runs at each of its measurements.  The truth has slip and disturbances the filters do not
model (``RoverTruth``), so this checks the calibration of Q and R, not an identity.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from gnc.parser.loader import load_file
from gnc.pipeline import analyse
from gnc.runtime.consistency import Consistency, chi2_interval, chi2_quantile
from gnc.runtime.executive import prepare
from gnc.runtime.rover import IDEAL, RoverTruth

ROOT = Path(__file__).resolve().parents[2]


def test_chi2_quantiles_and_intervals():
    assert chi2_quantile(0.95, 2) == pytest.approx(5.991464547, rel=1e-8)
    assert chi2_quantile(0.975, 3) == pytest.approx(9.348403604, rel=1e-8)
    assert chi2_quantile(0.025, 300) == pytest.approx(253.912, rel=2e-4)  # Wilson-Hilferty
    lo, hi = chi2_interval(3, 10)
    assert lo == pytest.approx(16.791 / 10, rel=1e-3) and hi == pytest.approx(46.979 / 10, rel=1e-3)


def test_nees_is_the_normalised_pose_error():
    c = Consistency(["gps"], [2])
    P = np.diag([0.04, 0.01, 0.0025, 1.0, 1.0])
    assert c.add_nees((0.0, 0.0, 0.0), np.array([0.2, 0.1, 0.05, 0, 0]), P) == pytest.approx(1 + 1 + 1)
    # the heading error is wrapped
    assert c.add_nees((0.0, 0.0, 3.1), np.array([0.0, 0.0, -3.1 + 0.0, 0, 0]), P) == pytest.approx(
        (2 * np.pi - 6.2) ** 2 / 0.0025)
    c.add_nis(0, 2.0)
    s = c.summary()
    assert s["nis"]["gps"]["samples"] == 1 and s["nis"]["gps"]["mean_per_dof"] == 1.0
    assert s["nees"]["samples"] == 2


def _batch(mission: str, runs: int):
    m = prepare(analyse(load_file(str(ROOT / mission))))
    return m, [m.fly((), seed=seed) for seed in range(runs)]


def _fraction_inside(values: np.ndarray, dof: int) -> float:
    """Fraction of columns (rows of the trace / measurement indices) whose average over the runs
    lies inside the 95% interval of an average of ``len(values)`` chi-square(dof) values."""
    lo, hi = chi2_interval(dof, values.shape[0])
    avg = values.mean(axis=0)
    return float(np.mean((avg >= lo) & (avg <= hi)))


# Measured (seeds 0..runs-1), docs/runtime.md "Consistency": map 95% of the rows inside, mean NEES
# 2.82 (interval of all samples 2.84-3.16), NIS rows 92-94% inside, per-run NIS/dof 0.81-0.96;
# scan 92% inside, mean NEES 2.14 (2.82-3.19: its speed and turn rate are conservative), NIS rows
# 85-98%, per-run NIS/dof 0.62-0.96. A consistent filter gives ~95% inside; the rows of one run are
# correlated in time, so a few-seed batch needs some slack.
@pytest.mark.parametrize("mission, runs, inside, nees_lo, nis_rows, nis_run", [
    ("examples/two_sites.gn", 4, 0.9, 0.85, 0.85, (0.7, 1.3)),
    pytest.param("examples/two_sites_scan.gn", 3, 0.85, 0.7, 0.8, (0.5, 1.5), marks=pytest.mark.slow),
])
def test_nominal_runs_are_consistent_within_95_percent_bounds(mission, runs, inside, nees_lo, nis_rows, nis_run):
    m, results = _batch(mission, runs)
    assert all(r.outcome == "completed" and r.site == "p1" for r in results)
    assert not any(e.kind == "health" for r in results for e in r.events)  # no false alarm
    n = min(len(r.trace) for r in results)
    nees = np.array([r.trace.columns["nees"][20:n] for r in results])  # after the first 2 s
    assert _fraction_inside(nees, 3) >= inside
    lo, hi = chi2_interval(3, nees.size)
    assert nees_lo * lo <= nees.mean() <= 1.15 * hi
    for j, name in enumerate(m.sensor_names):
        col = f"nis_{name}"
        per_run = [r.trace.columns[col][np.isfinite(r.trace.columns[col])] for r in results]
        k = min(len(p) for p in per_run)
        dof = results[0].consistency["nis"][name]["dof"]
        nis = np.array([p[:k] for p in per_run]) * dof  # the trace holds NIS per degree of freedom
        assert _fraction_inside(nis, dof) >= nis_rows, name
        for r in results:  # the per-run report says the same
            s = r.consistency["nis"][name]
            assert s["samples"] > 0 and nis_run[0] < s["mean_per_dof"] < nis_run[1], (name, s)


def test_the_truth_is_not_the_model():
    # Slip and disturbances make the true path differ from an ideal rover's under the same commands.
    from gnc.runtime.rover import Command, Rover
    from gnc.runtime.types import RoverState

    s0 = RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ideal, real = Rover(s0, truth=IDEAL), Rover(s0, truth=RoverTruth(), rng=np.random.default_rng(1))
    for _ in range(100):
        a = ideal.step(0.1, Command(0.5, 0.2))
        b = real.step(0.1, Command(0.5, 0.2))
    assert b.wheel_v == pytest.approx(a.v) and b.wheel_omega == pytest.approx(a.omega)  # same wheels
    assert 0.01 < np.hypot(a.x - b.x, a.y - b.y) < 0.5  # a few per cent of the 5 m driven
    assert real.step(0.0, Command(0, 0)) == b
    for _ in range(30):
        b = real.step(0.1, Command(0.0, 0.0))
    assert real.at_rest and b.v == 0.0 and b.omega == 0.0  # brakes on: no disturbance at rest
    with pytest.raises(ValueError, match="rng"):
        Rover(s0, truth=RoverTruth())
