"""Compiled (numba) sub-step loop of the true rover, :meth:`gnc.runtime.rover.Rover.step`: the very
function the plain-Python rover runs (:func:`gnc.runtime.rover._integrate`), compiled, so the two
give the same states bit for bit (the same floating-point operations in the same order; ``math.sin``
and ``math.cos`` are the C library's in both). A numba flight's rover uses it (:meth:`Rover.warm_up
<gnc.runtime.rover.Rover.warm_up>`): ~1 us a call of five sub-steps instead of ~7 us of interpreted
floats. Imported only when numba is installed and the flight is compiled.

The signature is explicit (compiled, or read from numba's cache, at import: in the loop's
constructor): an integer argument (a state given as ``RoverState(0, 0, 0, 0, 0, 0)``) is converted to
a float instead of compiling a second specialisation inside the flight.
"""

from __future__ import annotations

import numba
from numba import types as nt

from gnc.runtime.rover import _integrate

_F = nt.float64
#: ``(n, h, v_cmd, w_cmd, dv_max, dw_max, x, y, th, v, w, noisy, ps, pd, m_s, m_w, q_s, q_w, q_dv, q_dw,
#: sl, sw, d_v, d_w, buf, bi)``
_SIGNATURE = (nt.int64,) + (_F,) * 10 + (nt.boolean,) + (_F,) * 12 + (nt.float64[::1], nt.int64)

integrate = numba.njit(_SIGNATURE, cache=True, nogil=True)(_integrate)
