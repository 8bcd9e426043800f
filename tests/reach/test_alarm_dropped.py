"""The hard deadline survives an alarm whose exception Python drops.

An exception raised inside a ``__del__`` (or a gc or weakref callback) is "unraisable": Python
prints it and carries on.  The alarm therefore rings again until its context disarms it; without
that, one badly placed alarm loses ``--timeout`` altogether (seen under hypothesis' gc callback)."""

from __future__ import annotations

import time

import pytest

from gnc.backends.reach import policy


class _SpinsOnDeletion:
    def __del__(self):  # the first alarms ring in here and are dropped
        t = time.monotonic()
        while time.monotonic() - t < 0.6:
            pass


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_dropped_alarm_rings_again():
    budget = policy.Budget(10**6, 0.01, time.monotonic())
    t0 = time.monotonic()
    with pytest.raises(policy.OutOfTime):
        with policy.hard_deadline(budget):
            obj = _SpinsOnDeletion()
            time.sleep(max(policy.ALARM - 0.1, 0.0))  # the alarm then rings during __del__'s spin
            del obj
            while time.monotonic() - t0 < 10:  # a lost alarm would leave this loop to run out
                pass
            pytest.fail("the alarm was lost: the hard deadline never stopped the work")
