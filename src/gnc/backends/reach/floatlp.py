r"""A fast path for large LPs: HiGHS in floating point, every answer then certified exactly.

:func:`feasible` has the contract of :func:`gnc.backends.reach.exact.feasible` -- a rational point
checked against every row, or a Farkas/Motzkin certificate checked exactly -- but lets HiGHS do
the search:

1. equalities are eliminated exactly (as in :mod:`.exact`); HiGHS solves the remaining
   inequalities, maximising a common slack :math:`\varepsilon \in [0, 1]` of the strict rows;
2. *feasible* (and :math:`\varepsilon > 0` when there are strict rows): the float point is rounded
   to simple rationals, or else the rows it makes tight are solved exactly and the rest rounded;
   the exact back-substitution of the eliminated variables follows and **every original row is
   checked in Fraction arithmetic**;
3. *infeasible* (or :math:`\max\varepsilon = 0`): the support of HiGHS's dual ray (or duals)
   names a small subsystem of the presolved inequalities; :mod:`.exact` decides it and finds its
   certificate, which is lifted to the original rows (the equalities get the multipliers that
   cancel the rest, solved exactly) and **checked exactly against the whole system**.

Whenever a step does not confirm, the full exact simplex decides.  So HiGHS only proposes; no
answer rests on its floats.
"""

from __future__ import annotations

import os
import sys
from fractions import Fraction
from typing import Sequence

from gnc.backends.reach import exact
from gnc.backends.reach.exact import LPResult, Row, check_certificate, check_point

_TOL = 1e-9


class FloatLP:
    """One reusable HiGHS instance (built silently: its constructor prints a banner on fd 1)."""

    def __init__(self) -> None:
        import highspy

        self._highspy = highspy
        sys.stdout.flush()
        saved, devnull = os.dup(1), os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, 1)
            self.highs = highspy.Highs()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
            os.close(devnull)
        self.highs.setOptionValue("output_flag", False)
        self.fallbacks = 0

    def feasible(self, rows: Sequence[Row]) -> LPResult:
        answer = self._try(rows)
        if answer is not None:
            return answer
        self.fallbacks += 1
        return exact.feasible(rows)

    def maximize(self, rows: Sequence[Row], objective: dict) -> float | None:
        """The float optimum of ``objective`` over the closed ``rows`` (``None``: not optimal).

        A proposal only (the caller confirms any bound exactly); the same HiGHS that
        ``scipy.optimize.linprog(method="highs")`` runs, without importing scipy.
        """
        import numpy as np

        hs = self._highspy
        keys = sorted({k for r in rows for k in r.coeffs} | set(objective), key=repr)
        index = {k: i for i, k in enumerate(keys)}
        n = len(keys)
        h = self.highs
        h.clearModel()
        inf = hs.kHighsInf
        cost = np.zeros(n)
        for k, c in objective.items():
            cost[index[k]] = -float(c)
        h.addVars(n, np.full(n, -inf), np.full(n, inf))
        h.changeColsCost(n, np.arange(n, dtype=np.int32), cost)
        starts, idx, vals, lo, up = [], [], [], [], []
        for r in rows:
            starts.append(len(idx))
            for k, c in r.coeffs.items():
                idx.append(index[k])
                vals.append(float(c))
            rhs = float(r.rhs)
            lo.append(rhs if r.rel == "=" else -inf)
            up.append(rhs)
        m = len(rows)
        if m:
            h.addRows(m, np.array(lo), np.array(up), len(idx), np.array(starts, dtype=np.int32),
                      np.array(idx, dtype=np.int32), np.array(vals))
        h.run()
        if h.getModelStatus() != hs.HighsModelStatus.kOptimal:
            return None
        return -h.getInfo().objective_function_value

    # -- internals -----------------------------------------------------------------------------
    def _try(self, rows: Sequence[Row]) -> LPResult | None:
        import numpy as np

        hs = self._highspy
        prepared = exact.eliminate_equalities(rows)
        if prepared.contradiction:
            return None  # small and exact already: let the exact solver certify it
        ineqs = prepared.ineqs
        keys = sorted({k for cs, _, _ in ineqs for k in cs}, key=repr)
        if not ineqs:
            return None
        index = {k: i for i, k in enumerate(keys)}
        strict = any(rel == "<" for _, rel, _ in ineqs)
        n = len(keys) + (1 if strict else 0)
        eps = len(keys)
        h = self.highs
        h.clearModel()
        inf = hs.kHighsInf
        lower = np.full(n, -inf)
        upper = np.full(n, inf)
        cost = np.zeros(n)
        if strict:
            lower[eps], upper[eps], cost[eps] = 0.0, 1.0, -1.0
        h.addVars(n, lower, upper)
        h.changeColsCost(n, np.arange(n, dtype=np.int32), cost)
        starts, idx, vals, ub = [], [], [], []
        for cs, rel, rhs in ineqs:
            starts.append(len(idx))
            for k, c in cs.items():
                idx.append(index[k])
                vals.append(float(c))
            if rel == "<":
                idx.append(eps)
                vals.append(1.0)
            ub.append(float(rhs))
        m = len(ineqs)
        h.addRows(m, np.full(m, -inf), np.array(ub), len(idx), np.array(starts, dtype=np.int32),
                  np.array(idx, dtype=np.int32), np.array(vals))
        h.run()
        status = h.getModelStatus()
        if status == hs.HighsModelStatus.kOptimal:
            sol = h.getSolution()
            x = list(sol.col_value)
            if not strict or x[eps] > _TOL:
                return self._confirm_point(rows, prepared, keys, x)
            support = [i for i, y in enumerate(sol.row_dual) if abs(y) > _TOL]
            return self._confirm_infeasible(rows, prepared, support)
        if status == hs.HighsModelStatus.kInfeasible:
            _st, has_ray, ray = h.getDualRay()
            if not has_ray:
                return None
            support = [i for i, y in enumerate(ray) if abs(y) > _TOL]
            return self._confirm_infeasible(rows, prepared, support)
        return None

    def _confirm_point(self, rows, prepared, keys, x) -> LPResult | None:
        from gnc.backends.reach.witness import exact_on_active

        for den in (1, 10, 1000, 10**6):
            values = {k: Fraction(x[i]).limit_denominator(den) for i, k in enumerate(keys)}
            point = exact.back_substitute(values, prepared.subs)
            _complete(point, rows)
            if check_point(rows, point):
                return LPResult(True, point)
        # implied equalities: solve the rows the float point makes tight exactly, round the rest
        ineq_rows = [Row(cs, "<=" if rel == "<" else rel, rhs) for cs, rel, rhs in prepared.ineqs]
        x_keys = [x[i] for i in range(len(keys))]
        active = []
        for j, r in enumerate(ineq_rows):
            lhs = sum(float(c) * x_keys[keys.index(k)] for k, c in r.coeffs.items())
            if float(r.rhs) - lhs <= 1e-7 * max(1.0, abs(float(r.rhs))):
                active.append(j)
        for den in (1000, 10**6):
            values = exact_on_active(ineq_rows, keys, active, x_keys, den)
            if values is None:
                return None
            point = exact.back_substitute(values, prepared.subs)
            _complete(point, rows)
            if check_point(rows, point):
                return LPResult(True, point)
        return None

    def _confirm_infeasible(self, rows, prepared, support) -> LPResult | None:
        """Certify with the presolved rows HiGHS names, then lift the certificate to ``rows``.

        A presolved inequality is its original row plus a combination of equalities, so a
        certificate ``y'`` of the presolved subsystem becomes one of the original system by giving
        each equality the multiplier ``z`` that cancels what is left: ``sum_e z_e a_e = -sum_j y'_j a_j``
        (solved exactly).  The lifted certificate is checked against every original row.
        """
        support = [j for j in support if j < len(prepared.ineqs)]
        sub = [Row(*prepared.ineqs[j]) for j in support]
        result = exact.feasible(sub)
        if result.feasible:
            return None
        ineq_positions = [i for i, r in enumerate(rows) if r.rel != "="]
        eq_positions = [i for i, r in enumerate(rows) if r.rel == "="]
        cert: dict[int, Fraction] = {}
        residual: dict = {}
        for local, y in result.certificate.items():
            i = ineq_positions[support[local]]
            cert[i] = y
            for k, c in rows[i].coeffs.items():
                residual[k] = residual.get(k, Fraction(0)) + y * c
        if any(v != 0 for v in residual.values()):
            z = exact.solve_combination([rows[e].coeffs for e in eq_positions], {k: -v for k, v in residual.items()})
            if z is None:
                return None
            for local, value in z.items():
                if value != 0:
                    cert[eq_positions[local]] = value
        if not check_certificate(rows, cert):
            return None
        return LPResult(False, None, cert)


def _complete(point: dict, rows) -> None:
    for r in rows:
        for k in r.coeffs:
            point.setdefault(k, Fraction(0))
