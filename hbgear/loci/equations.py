"""The orbit equations behind the loci: :math:`G(X; \\Omega, p) = 0` with its Jacobians,
by shooting (:class:`ShootingEquations`) or by harmonic balance (:class:`HBEquations`),
at any value of the second parameter ``p`` (the model rebuilt by ``model.replace``).

Shooting: :math:`G = X - \\Phi_{PT}(X)`, :math:`G_X = I - M` and :math:`G_\\Omega =
-\\partial\\Phi/\\partial\\Omega` from the variational and sensitivity equations
(:mod:`hbgear.shooting.periodmap`), all integrated at the state's tolerance.  The
grazing system also needs the state and its derivatives at an instant :math:`t_g =
\\varphi/\\Omega` inside the period: the same flow is stopped there.

HB: :math:`G = R(X, \\Omega)` of :func:`hbgear.frc.make_problem` (AFT, condensed onto
``lam`` for the gear), with its analytic Jacobians; ``lam`` at a phase is linear in
the harmonics.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..frc import make_problem
from ..hb import hill
from ..shooting import ParameterFamily, ShootingOptions
from ..shooting.orbit import floquet
from ..timedomain import IntegrationError

CACHE = 4          # models (values of the second parameter) kept: the point, +h, a retry
EVAL_CACHE = 8     # evaluations kept (a Jacobian reads the residual's, the hooks the last)


@dataclass
class Evaluation:
    """``G``, ``G_X`` (and ``G_Omega`` for ``order = 2``) at one point, with the extremes of
    ``lam`` where the method gives them."""

    G: np.ndarray
    GX: np.ndarray
    GW: np.ndarray | None
    lam_min: float = np.nan
    lam_max: float = np.nan


def _backlash(system_at, value):
    if np.ndim(value):
        return np.array([_backlash(system_at, v) for v in np.asarray(value).ravel()])
    mesh = system_at(float(value)).mesh
    return np.nan if mesh is None else float(mesh.b)


class _Cached:
    def __init__(self):
        self._models = OrderedDict()
        self._evals = []
        self.nfev = 0

    def _model(self, value, build):
        key = float(value)
        m = self._models.get(key)
        if m is None:
            m = build(key)
            self._models[key] = m
            while len(self._models) > CACHE:
                self._models.popitem(last=False)
        else:
            self._models.move_to_end(key)
        return m

    def _lookup(self, key):
        for k, v in reversed(self._evals):
            if k[1:3] == key[1:3] and k[0] >= key[0] and np.array_equal(k[-1], key[-1]):
                return v
        return None

    def _store(self, key, v):
        self._evals.append((key, v))
        del self._evals[:-EVAL_CACHE]

    def _cached(self, X, omega, value, order, compute):
        """``compute(X)`` (an :class:`Evaluation`, or None on failure), unless an evaluation
        of at least ``order`` at the same point is cached; counted in ``nfev``."""
        X = np.asarray(X, dtype=float)
        key = (order, float(omega), float(value), X)
        hit = self._lookup(key)
        if hit is not None:
            return hit
        out = compute(X)
        if out is None:
            return None
        self.nfev += 1
        self._store((order, float(omega), float(value), X.copy()), out)
        return out


class ShootingEquations(_Cached):
    """The period map of ``model`` with ``second = value``, period ``P``.

    Parameters
    ----------
    model : System
    second : str
        The field of ``model.params`` varied along the locus.
    period : int
    options : ShootingOptions
        ``integrator`` sets the tolerance of every integration (state, monodromy and
        sensitivity alike: the defining systems difference the monodromy).
    """

    method = "shooting"

    def __init__(self, model, second, period, options=None):
        super().__init__()
        self.model, self.second, self.period = model, second, int(period)
        self.options = options or ShootingOptions()
        self.n = 2 * model.ndof
        self.mesh = model.mesh

    def family(self, value):
        return self._model(value, lambda v: ParameterFamily(
            self.model.replace(**{self.second: v}), "omega", None, self.period,
            self.options.integrator, None))

    def evaluate(self, X, omega, value, order=2):
        """:class:`Evaluation` at ``X``, or None where the integration fails."""
        def compute(X):
            try:
                v = self.family(value).at(omega)(X, order)
            except (IntegrationError, ValueError):
                return None
            return Evaluation(X - v.x1, np.eye(self.n) - v.monodromy,
                              None if order < 2 else -v.dphi_dp, v.lam_min, v.lam_max)
        return self._cached(X, omega, value, order, compute)

    def b(self, value):
        """The backlash ``b`` of the model at ``value`` (array-like: each)."""
        return _backlash(lambda v: self.family(v).system, value)

    def multipliers(self, ev):
        return floquet(np.eye(self.n) - ev.GX)

    def grazing(self, X, omega, value, phi, order=2):
        """The orbit's state at the phase :math:`\\varphi = \\Omega t_g` and the period map.

        Returns ``(ev, xg, Yg, dxg_dW, fg)``: the :class:`Evaluation`, the state at
        :math:`t_g`, its derivatives by ``X`` (2n, 2n) and by Omega at fixed phase
        (:math:`s(t_g) - f(t_g)\\,\\varphi/\\Omega^2`), and the field there (the
        derivatives are None for ``order = 0``); None where the integration fails.
        """
        pm = self.family(value).at(omega)
        n2 = self.n
        tg = float(phi) / float(omega)
        span = pm.span
        try:
            if order == 0:
                flow = pm.flow(0)
                flow.reset(X)
                ext = np.array([np.inf, -np.inf])
                xg, _ = flow.advance(X, 0.0, tg, extremes=ext) if tg > 0 else (np.array(X, float), None)
                x1, _ = flow.advance(xg, tg, span, extremes=ext)
                self.nfev += 1
                ev = Evaluation(X - x1, None, None, float(ext[0]), float(ext[1]))
                return ev, xg, None, None, flow.field(tg, xg)
            flow = pm.flow(n2 + 1)
            obs = pm.observable
            ntan = pm._ntan()
            y = np.zeros(n2 * (1 + flow.ncol))
            y[:n2] = X
            y[n2:n2 * (ntan + 1)] = (np.eye(n2) if obs is None else obs.basis.T).ravel()
            flow.reset(y)
            ext = np.array([np.inf, -np.inf])
            yg = flow.advance(y, 0.0, tg, extremes=ext)[0] if tg > 0 else y.copy()
            y1, _ = flow.advance(yg, tg, span, extremes=ext)
        except (IntegrationError, ValueError):
            return None
        self.nfev += 1

        def jac(yy, t):
            cols = yy[n2:n2 * (ntan + 1)].reshape(ntan, n2).T
            return cols.copy() if obs is None else obs.monodromy(cols, t)

        xg, x1 = yg[:n2].copy(), y1[:n2].copy()
        M = jac(y1, span)
        dphi = y1[n2 * (ntan + 1):] - flow.field(span, x1) * (span / pm.omega)
        fg = flow.field(tg, xg)
        dxg = yg[n2 * (ntan + 1):] - fg * (float(phi) / float(omega) ** 2)
        ev = Evaluation(X - x1, np.eye(n2) - M, -dphi, float(ext[0]), float(ext[1]))
        return ev, xg, jac(yg, tg), dxg, fg

    def lam_index(self):
        """Indices of ``lam`` and ``lam'`` in the state ``[q, q']``."""
        d = self.mesh.dof
        return d, self.model.ndof + d

    def samples(self, X, omega, value, count=256):
        """``(phases, lam)`` over the period: ``count`` samples of ``lam`` on the orbit."""
        pm = self.family(value).at(omega)
        flow = pm.flow(0)
        flow.reset(X)
        t = pm.span * np.arange(count) / count
        _, ys = flow.advance(X, 0.0, pm.span, t)
        return omega * t, ys[:, self.mesh.dof]


class HBEquations(_Cached):
    """The harmonic-balance residual of ``model`` with ``second = value``.

    Parameters
    ----------
    model : System
    second : str
    harmonics, subharmonic, samples, aft
        As :func:`hbgear.frc.make_problem` (``method="aft"``).
    """

    method = "hb"

    def __init__(self, model, second, harmonics=15, subharmonic=1, samples=None, aft="auto",
                 condense=None):
        super().__init__()
        self.model, self.second = model, second
        self.settings = (int(harmonics), int(subharmonic), samples, aft)
        self.condense = condense
        self.mesh = model.mesh
        self.n = self.problem(getattr(model.params, second)).size

    def problem(self, value):
        H, nu, N, aft = self.settings
        return self._model(value, lambda v: make_problem(
            self.model.replace(**{self.second: v}), "aft", H, nu, N, self.condense, aft))

    def evaluate(self, X, omega, value, order=2):
        """:class:`Evaluation` (residual, Jacobian, ``dR/dOmega``) at ``X``, or None where
        the residual fails."""
        def compute(X):
            try:
                return Evaluation(*self.problem(value).residual(X, omega))
            except (ValueError, FloatingPointError):
                return None
        return self._cached(X, omega, value, order, compute)

    def b(self, value):
        """The backlash ``b`` of the model at ``value`` (array-like: each)."""
        return _backlash(lambda v: self.problem(v).system, value)

    def doubled(self, value):
        """The problem of period :math:`2 \\nu T` (``2H`` harmonics of :math:`\\Omega/2\\nu`,
        the same frequencies and their halves) at ``value``, with the embedding of this
        problem's unknowns (harmonic ``k`` to ``2k``) and the indices of the odd
        (half-frequency) harmonics."""
        H, nu, N, aft = self.settings
        key = ("doubled", float(value))
        hit = self._models.get(key)
        if hit is not None:
            return hit
        pb = make_problem(self.model.replace(**{self.second: float(value)}), "aft", 2 * H, 2 * nu,
                          None if N is None else 2 * N, None, aft)
        m = self.problem(value).dofs.size
        rows = [0] + [r for k in range(1, H + 1) for r in (4 * k - 1, 4 * k)]
        embed = np.array([r * m + i for r in rows for i in range(m)])
        odd = np.array([r * m + i for j in range(1, 2 * H + 1, 2) for r in (2 * j - 1, 2 * j)
                        for i in range(m)])
        self._models[key] = (pb, embed, odd)
        while len(self._models) > 2 * CACHE:
            self._models.popitem(last=False)
        return pb, embed, odd

    def extremes(self, X, value):
        lo, hi = self.problem(value).extrema(X)
        return float(lo), float(hi)

    def multipliers_at(self, X, omega, value):
        return hill(self.problem(value), X, omega).multipliers

    def lam_basis(self, value, phi):
        """``(b0, b1, b2)``: the rows that give ``lam``, ``dlam/dphi`` and ``d2lam/dphi^2`` at
        the phase ``phi`` of the base frequency ``Omega / nu`` from ``X`` (linear in ``X``)."""
        pb = self.problem(value)
        fo = pb.fourier
        m = pb.dofs.size
        pos = pb._dof_position(None)
        B, dB = fo.basis(np.array([float(phi)]))
        B, dB = np.asarray(B).reshape(-1), np.asarray(dB).reshape(-1)
        ddB = dB @ fo.D
        rows = np.zeros((3, fo.size * m))
        for r, vec in enumerate((B, dB, ddB)):
            rows[r, pos::m] = vec
        return rows

    def samples(self, X, omega, value, count=256):
        phases = 2 * np.pi * np.arange(count) / count
        rows = [self.lam_basis(value, ph)[0] for ph in phases]
        return phases, np.array(rows) @ np.asarray(X, float)
