"""A flight's trace: one row per record period, written as CSV or Parquet.

:class:`Recorder` accumulates the rows of a flight (raw copies of the true state, every filter's
state and covariance diagonal, the health levels); :meth:`Recorder.finish` builds the columns
once, at the end, into a :class:`Trace`. The rover loop (:mod:`gnc.runtime.loop`) records a row
every ``record_period``; the goal executive adds its own columns (:mod:`gnc.runtime.executive`).
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from gnc.output import write_atomic
from gnc.runtime.kalman import STATE_NAMES
from gnc.runtime.types import RoverState

if TYPE_CHECKING:
    from gnc.runtime.health import Health
    from gnc.runtime.kalman import FilterBank

__all__ = ["Recorder", "Trace"]


@dataclass(frozen=True, slots=True, eq=False)
class Trace:
    """Columns of a drive's trace (one row per ``record_period``).

    Attributes
    ----------
    columns : dict of str to numpy.ndarray
        ``t``; ``true_x .. true_omega``; for every filter ``k`` (named by its sensors joined with
        ``+``) ``f{k}_x .. f{k}_omega`` and ``f{k}_var_x .. f{k}_var_omega`` (covariance diagonal);
        ``selected`` (filter index, 0 = dead reckoning), ``dead_reckoning``; ``est_x .. est_omega``
        (the selected estimate); ``health_<sensor>`` and ``system_health`` (``Health`` values);
        ``leg`` (index into ``legs``) and ``deviation`` (true deviation from the current leg, m).
    filters : tuple of str
        Name of filter ``k`` at position ``k - 1``.
    sensors : tuple of str
    legs : tuple of str
    """

    columns: dict[str, np.ndarray]
    filters: tuple[str, ...]
    sensors: tuple[str, ...]
    legs: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.columns["t"])

    def to_csv(self, path: str | os.PathLike) -> None:
        """Write the trace as CSV (atomically; header row, full float precision)."""
        names = list(self.columns)
        data = [self.columns[name] for name in names]
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(names)
        for row in zip(*(col.tolist() for col in data)):
            writer.writerow([repr(v) if isinstance(v, float) else v for v in row])
        write_atomic(path, buf.getvalue())

    def to_parquet(self, path: str | os.PathLike) -> None:
        """Write the trace as Parquet (needs pyarrow, imported here)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({name: col for name, col in self.columns.items()})
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        write_atomic(path, sink.getvalue().to_pybytes())

    def write(self, path: str | os.PathLike) -> None:
        """Write CSV or Parquet by the file's suffix (``.parquet``/``.pq`` is Parquet)."""
        if str(path).lower().endswith((".parquet", ".pq")):
            self.to_parquet(path)
        else:
            self.to_csv(path)


class Recorder:
    """Accumulates the rows of a drive's :class:`Trace` (raw copies; columns are built once, at the end).

    Each :meth:`add` keeps the true state, every filter's state and covariance diagonal and the
    health levels of one instant; :meth:`finish` wraps headings to ``(-pi, pi]``, splits the
    columns and returns the :class:`Trace` (row appends into arrays would dominate a fast run).

    Parameters
    ----------
    bank : FilterBank
        The filter bank whose rows are recorded (read at every :meth:`add`).
    sensors : sequence of str
        Sensor names, in the bank's order (they name the ``health_<sensor>`` columns).
    n_legs : int
        Number of legs of the route (the ``leg`` column indexes them; kept for the caller's checks).
    """

    def __init__(self, bank: FilterBank, sensors: Sequence[str], n_legs: int) -> None:
        self.bank = bank
        self.sensors = tuple(sensors)
        self.rows: list[np.ndarray] = []
        nf = bank.n_rows - 1
        self.filter_names = tuple("+".join(sorted(bank.sensors_of(k), key=sensors.index)) for k in range(1, nf + 1))
        self.names = (
            ["t"]
            + [f"true_{c}" for c in STATE_NAMES]
            + [f"f{k}_{c}" for k in range(1, nf + 1) for c in STATE_NAMES]
            + [f"f{k}_var_{c}" for k in range(1, nf + 1) for c in STATE_NAMES]
            + ["selected", "dead_reckoning"]
            + [f"est_{c}" for c in STATE_NAMES]
            + [f"health_{s}" for s in sensors]
            + ["system_health", "leg", "deviation"]
        )
        self._int_columns = {"selected", "dead_reckoning", "system_health", "leg"} | {
            f"health_{s}" for s in sensors
        }

    def add(self, state: RoverState, selected: int, levels, system: Health, leg: int, dev: float) -> None:
        """Record one row.

        Parameters
        ----------
        state : RoverState
            The true state.
        selected : int
            Index of the selected filter (0: dead reckoning).
        levels : mapping of str to Health
            Every sensor's health.
        system : Health
            The derived (system) health.
        leg : int
            Index of the current leg (-1: none).
        dev : float
            True deviation from the current leg (m).
        """
        bank = self.bank
        # Raw copies only; headings are wrapped and columns split once, in finish().
        head = [state.t, state.x, state.y, state.theta, state.v, state.omega]
        tail = [selected, float(selected == 0)]
        tail += [int(levels[s]) for s in self.sensors] + [int(system), leg, dev]
        self.rows.append((head, bank.x.copy(), bank.P.diagonal(axis1=1, axis2=2).copy(), tail))

    def finish(self, legs: tuple[str, ...]) -> Trace:
        """The :class:`Trace` of the rows so far, for a route of ``legs`` (names)."""
        n = len(self.rows)
        rows = self.bank.n_rows
        head = np.array([r[0] for r in self.rows], dtype=float).reshape(n, 6)
        x = np.array([r[1] for r in self.rows], dtype=float).reshape(n, rows, 5)
        var = np.array([r[2] for r in self.rows], dtype=float).reshape(n, rows, 5)
        tail = np.array([r[3] for r in self.rows], dtype=float).reshape(n, -1)
        x[:, :, 2] = np.pi - np.mod(np.pi - x[:, :, 2], 2.0 * np.pi)
        selected = tail[:, 0].astype(np.int64)
        est = x[np.arange(n), selected]
        data = np.hstack(
            [head, x[:, 1:].reshape(n, -1), var[:, 1:].reshape(n, -1), tail[:, :2], est, tail[:, 2:]]
        )
        columns = {}
        for i, name in enumerate(self.names):
            col = data[:, i]
            columns[name] = col.astype(np.int64) if name in self._int_columns else col.copy()
        return Trace(columns=columns, filters=self.filter_names, sensors=self.sensors, legs=legs)
