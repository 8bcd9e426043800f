"""The rover's sub-step integrator against a plain transcription of its documented equations.

:meth:`Rover.step` is written for speed (inlined clipping, the sines of an arc's end reused as the
next arc's start); the reference below is the module docstring's equations, written plainly, in
the same order of floating-point operations, so the two must agree exactly.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gnc.runtime.rover import IDEAL, Command, Rover, RoverLimits, RoverTruth, wrap_angle
from gnc.runtime.types import RoverState


def _reference(state, wheels, slip, buf, bi, dt, command, lim, truth, step_s, rng):
    """One ``step`` of the documented model: ``(state, wheels, slip, buf, bi)`` after it."""
    v_cmd = min(max(command.v, -lim.v_max), lim.v_max)
    w_cmd = min(max(command.omega, -lim.omega_max), lim.omega_max)
    n = max(1, math.ceil(dt / step_s - 1e-9))
    h = dt / n
    x, y, th = state.x, state.y, state.theta
    v, w = wheels
    sl, sw, d_v, d_w = slip
    ps, pd = math.exp(-h / truth.slip_tau), math.exp(-h / truth.noise_tau)
    qs, qd = math.sqrt(1.0 - ps * ps), math.sqrt(1.0 - pd * pd)
    vg = wg = 0.0
    for _ in range(n):
        if bi + 4 > len(buf):
            buf, bi = rng.standard_normal(4096).tolist(), 0
        sl = truth.slip + ps * (sl - truth.slip) + qs * truth.slip_sd * buf[bi]
        sw = truth.yaw_slip + ps * (sw - truth.yaw_slip) + qs * truth.yaw_slip_sd * buf[bi + 1]
        d_v = pd * d_v + qd * truth.v_noise * buf[bi + 2]
        d_w = pd * d_w + qd * truth.omega_noise * buf[bi + 3]
        bi += 4
        v += min(max(v_cmd - v, -lim.accel_max * h), lim.accel_max * h)
        w += min(max(w_cmd - w, -lim.alpha_max * h), lim.alpha_max * h)
        if v == 0.0 and w == 0.0:
            vg = wg = 0.0
            continue
        vg, wg = (1.0 - sl) * v + d_v, (1.0 - sw) * w + d_w
        dth = wg * h
        if abs(dth) < 1e-9:
            x += vg * h * math.cos(th)
            y += vg * h * math.sin(th)
        else:
            x += (vg / wg) * (math.sin(th + dth) - math.sin(th))
            y -= (vg / wg) * (math.cos(th + dth) - math.cos(th))
        th += dth
    out = RoverState(state.t + dt, x, y, wrap_angle(th), vg, wg, v, w)
    return out, (v, w), (sl, sw, d_v, d_w), buf, bi


_COMMANDS = st.tuples(
    st.sampled_from([0.0, 0.3, -0.2, 2.0, 1e-12]) | st.floats(-1.5, 1.5),
    st.sampled_from([0.0, 1e-12, -0.5, 3.0]) | st.floats(-1.5, 1.5),
    st.sampled_from([0.0, 0.05, 0.1, 0.013, 0.5]),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(_COMMANDS, min_size=1, max_size=60), st.integers(0, 2**16))
def test_the_integrator_is_the_documented_model(commands, seed):
    lim, truth = RoverLimits(), RoverTruth()
    s0 = RoverState(0.0, 1.0, -2.0, 3.1, 0.0, 0.0)
    rover = Rover(s0, lim, truth=truth, rng=np.random.default_rng(seed))
    ref_rng = np.random.default_rng(seed)
    state, wheels, slip, buf, bi = s0, (0.0, 0.0), (truth.slip, truth.yaw_slip, 0.0, 0.0), [], 0
    for v, omega, dt in commands:
        got = rover.step(dt, Command(v, omega))
        if dt == 0.0:
            assert got == state
            continue
        state, wheels, slip, buf, bi = _reference(state, wheels, slip, buf, bi, dt, Command(v, omega), lim, truth,
                                                  rover.step_s, ref_rng)
        assert got == state


@settings(max_examples=15, deadline=None)
@given(st.lists(_COMMANDS, min_size=1, max_size=80), st.integers(0, 2**16), st.booleans())
def test_the_compiled_rover_is_the_plain_one_bit_for_bit(commands, seed, ideal):
    """A numba flight's rover (``warm_up(True)``: the same sub-step function compiled) gives the
    same states as the plain-Python one, exactly, across refills of its normal draws (1024 sub-steps)."""
    pytest.importorskip("numba")
    truth = IDEAL if ideal else RoverTruth()
    s0 = RoverState(0, 1, -2, 3, 0, 0)  # integers: converted, not a second specialisation
    rovers = [Rover(s0, RoverLimits(), truth=truth, rng=np.random.default_rng(seed)) for _ in range(2)]
    rovers[1].warm_up(True)
    for v, omega, dt in commands * 3:
        assert rovers[0].step(dt, Command(v, omega)) == rovers[1].step(dt, Command(v, omega))
    from gnc.runtime._rover_numba import integrate

    assert len(integrate.signatures) == 1


def test_the_rover_returns_to_plain_floats_after_a_compiled_warm_up():
    """``warm_up(False)`` after ``warm_up(True)`` gives the Python integrator its draws as floats
    again (numpy scalars would make every state's fields numpy scalars: the same values, slower)."""
    pytest.importorskip("numba")
    rover = Rover(RoverState(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), RoverLimits(), truth=RoverTruth(),
                  rng=np.random.default_rng(1))
    rover.warm_up(True)
    rover.step(0.05, Command(0.5, 0.1))
    rover.warm_up(False)
    state = rover.step(0.05, Command(0.5, 0.1))
    assert all(type(v) is float for v in (state.x, state.y, state.theta, state.v, state.omega))
