"""The ``P``-period map of a periodically forced system and its derivatives.

For ``x' = F(t, x; p)`` with excitation period :math:`T = 2\\pi/\\Omega`, the
map is :math:`\\Phi(X_0) = x(P T; X_0)` from :math:`x(0) = X_0`
(docs: Theory, shooting).  Alongside the state the
flow integrates

- the variational equations :math:`Y' = F_x Y`, :math:`Y(0) = I`, so that
  :math:`Y(PT) = \\partial \\Phi / \\partial X_0` is the monodromy matrix;
- optionally the sensitivity equation :math:`s' = F_x s + F_p`, :math:`s(0) = 0`
  (:class:`hbgear.timedomain.Flow` with ``sensitivity=``), which gives

  .. math::

      \\frac{d\\Phi}{dp} = s(PT) \\quad (p \\ne \\Omega), \\qquad
      \\frac{d\\Phi}{d\\Omega} = s(PT) - F(PT, \\Phi)\\, \\frac{PT}{\\Omega},

  the second term because the end time :math:`PT = 2\\pi P/\\Omega` moves with
  :math:`\\Omega`.

The dead-zone crossings are located exactly by the integrator and the vector
field is continuous across them, so no saltation matrix is needed.
"""
from __future__ import annotations

import math
from collections import OrderedDict

import numpy as np

from ..hb.reduction import observable_split
from ..model.params import check_omega
from ..timedomain import Flow
from .corrector import correct as _correct
from .values import OMEGA, MapValue

FLOW_CACHE = 6   # period maps kept per parameter value (a continuation step touches 2 or 3)


class PeriodMap:
    """:math:`X_0 \\mapsto \\Phi_{PT}(X_0)` of ``system`` at ``omega``, with derivatives.

    Parameters
    ----------
    system : System
    omega : float
    period : int
        ``P``, the number of excitation periods.
    integrator : IntegratorOptions
    param : str or None
        The parameter of the sensitivity column (``"omega"`` or a field of
        ``system.params``); None for no sensitivity.
    template : PeriodMap, optional
        A map of the same model, period and options at another frequency:
        its flows are re-targeted (:meth:`hbgear.timedomain.Flow.at_omega`).
    grid_tangents : bool
        Carry the monodromy's columns on the grid propagators (when
        ``integrator.propagator`` and the model allow them): they cost a
        few periods to build at each frequency and then make every period
        about four times cheaper, which pays for long periods ``P`` and
        Newton iterations at one frequency.
    jacobian : IntegratorOptions, optional
        Tolerances of the integrations that carry the tangent columns (the
        monodromy and the sensitivity), when looser than ``integrator``
        (:attr:`hbgear.shooting.ShootingOptions.jacobian_rtol`): the map
        ``Phi`` itself is then integrated separately at ``integrator``'s
        accuracy, unless the caller only wants the derivatives.
    """

    def __init__(self, system, omega, period, integrator, param=None, template=None,
                 grid_tangents=False, jacobian=None):
        self.system = system
        self.omega = check_omega(omega)
        self.period = int(period)
        self.n2 = 2 * system.ndof
        self.param = param
        self._template = None
        if template is not None:   # same model and options at another Omega: patch, do not pack
            self.observable, self.split = template.observable, template.split
            self._flows = {0: template.flow(0).at_omega(self.omega)}
            self._template = template        # the tangent flows on first use (flow())
        else:
            # the monodromy from the tangent columns of the observed directions only
            # (hbgear.hb.reduction.ObservableSplit: 4 of 14 on the gear)
            self.observable = observable_split(system)
            jac = integrator if jacobian is None else jacobian
            base = Flow(system, self.omega, jac, ncol=self._ntan() + (1 if param is not None else 0),
                        sensitivity=param, grid_tangents=grid_tangents).use_split(self.observable)
            state = base.with_columns(0) if jac == integrator else Flow(
                system, self.omega, integrator).use_split(self.observable)
            self.split = state.options != base.options   # the state is integrated on its own
            self._flows = {0: state}
            self._add_tangent_flows(base)
        self.span = self.period * 2 * math.pi / self.omega
        self.nfev = 0   # map evaluations (each one integration over P T)

    def _add_tangent_flows(self, base):
        self._flows[self.n2] = base.with_columns(self._ntan())
        if self.param is not None:
            self._flows[self.n2 + 1] = base

    def _ntan(self):
        """Tangent columns integrated for the monodromy."""
        return self.n2 if self.observable is None else self.observable.basis.shape[1]

    def flow(self, ncol=0):
        """The flow of the state (``ncol = 0``), of the monodromy (``2n``) or of the
        monodromy and the sensitivity (``2n + 1``).  With an
        :class:`~hbgear.hb.reduction.ObservableSplit` the monodromy's flow carries one
        tangent column per observed direction instead of ``2n``."""
        if ncol not in self._flows and self._template is not None:
            top = self.n2 + (1 if self.param is not None else 0)
            self._add_tangent_flows(self._template.flow(top).at_omega(self.omega))
            self._template = None
        return self._flows[ncol]

    def __call__(self, x0, order=1, state=True):
        """Evaluate the map at ``x0``.

        Parameters
        ----------
        x0 : array_like, shape (2n,)
        order : {0, 1, 2}
            0: the state only; 1: with the monodromy; 2: also ``dPhi/dp``.
        state : bool
            With ``order >= 1`` and a looser ``jacobian`` tolerance, also
            integrate ``Phi(x0)`` (and the extremes) at the state's accuracy;
            ``False`` takes them from the tangent run (``MapValue.exact`` is
            then False).

        Raises
        ------
        hbgear.timedomain.IntegrationError
        """
        x0 = np.asarray(x0, dtype=float)
        n2 = self.n2
        if order == 2 and self.param is None:
            raise ValueError("this period map was built without a parameter sensitivity")
        flow = self.flow({0: 0, 1: n2, 2: n2 + 1}[order])
        ncol, ntan = flow.ncol, self._ntan() if order else 0
        obs = self.observable
        y = np.zeros(n2 * (1 + ncol))
        y[:n2] = x0
        if ncol:
            y[n2:n2 * (ntan + 1)] = (np.eye(n2) if obs is None else obs.basis.T).ravel()
        flow.reset(y)
        ext = np.array([np.inf, -np.inf])
        y1, _ = flow.advance(y, 0.0, self.span, extremes=ext)
        self.nfev += 1
        x1 = y1[:n2].copy()
        M = None
        if ncol:
            cols = y1[n2:n2 * (ntan + 1)].reshape(ntan, n2).T
            M = cols.copy() if obs is None else obs.monodromy(cols, self.span)
        exact = not (ncol and self.split)
        if ncol and self.split and state:
            sflow = self.flow(0)
            sflow.reset(x0)
            ext = np.array([np.inf, -np.inf])
            x1, _ = sflow.advance(x0, 0.0, self.span, extremes=ext)
            exact = True
        dp = None
        if order == 2:
            dp = y1[n2 * (ntan + 1):].copy()
            if self.param == OMEGA:
                dp -= flow.field(self.span, x1) * (self.span / self.omega)
        return MapValue(x1, M, dp, float(ext[0]), float(ext[1]), exact)


    def retarget(self, omega):
        """Move this map to another excitation frequency in place (``param == "omega"``):
        its flows are re-targeted (:meth:`hbgear.timedomain.Flow.retarget`), keeping their
        step sizes.  For a caller that owns the map and steps it along ``Omega`` (the
        natural CPNF); a map shared through :meth:`ParameterFamily.at` must not move.
        Returns the map."""
        if self.param != OMEGA:
            raise ValueError(f"only a map continued in omega can be re-targeted, not {self.param!r}")
        self.omega = check_omega(omega)
        for f in self._flows.values():     # (flows not made yet follow self.omega when they are)
            h = f.h
            f.retarget(self.omega)
            f.h = h
        self.span = self.period * 2 * math.pi / self.omega
        self.__dict__.pop("_null", None)
        return self

    def correct(self, x, H, tol, order=2):
        """Correct the predicted orbit ``x`` from the inverse Jacobian ``H`` of a nearby
        orbit and linearise the map at the result: :func:`hbgear.shooting.corrector.correct`.

        Returns
        -------
        Correction or None
            None when the corrector stalls (the caller falls back to Newton).
        """
        return _correct(self, x, H, tol, order)

    def _null_part(self):
        """The monodromy's exact part on the unobservable subspace, ``Qn e^{A_nn PT} Qn^T``,
        and the basis the tangent columns start along (cached)."""
        if "_null" not in self.__dict__:
            obs = self.observable
            if obs is None:
                self._null = (np.zeros((self.n2, self.n2)), np.eye(self.n2))
            else:
                self._null = (np.ascontiguousarray(obs.null_part(self.span)),
                              np.ascontiguousarray(obs.basis))
        return self._null


class ParameterFamily:
    """Period maps of one model along a parameter ``p`` (Omega or a model parameter).

    Parameters
    ----------
    system : System
        The model at the starting parameter value.
    param : str
        ``"omega"`` or the name of a field of ``system.params``.
    omega : float or None
        The fixed excitation frequency when ``param`` is not ``"omega"``.
    period : int
    integrator : IntegratorOptions
    jacobian : IntegratorOptions, optional
        Tolerances of the tangent integrations (:class:`PeriodMap`).
    """

    def __init__(self, system, param, omega, period, integrator, jacobian=None):
        if param != OMEGA:
            if system.params is None or not hasattr(system.params, param):
                known = sorted(vars(system.params)) if system.params is not None else []
                raise ValueError(f"param must be 'omega' or a parameter of the model {known}, "
                                 f"got {param!r}")
            if omega is None:
                raise ValueError(f"continuation in {param!r} needs a fixed omega")
            omega = check_omega(omega)
        self.system, self.param, self.omega = system, param, omega
        self.period = int(period)
        self.integrator = integrator
        self.jacobian = jacobian
        self._maps = OrderedDict()

    def system_at(self, p):
        if self.param == OMEGA:
            return self.system
        return self.system.replace(**{self.param: float(p)})

    def omega_at(self, p):
        return float(p) if self.param == OMEGA else self.omega

    def value(self):
        """The parameter value of the starting model."""
        if self.param == OMEGA:
            return self.omega
        return float(getattr(self.system.params, self.param))

    def at(self, p, period=None):
        """The :class:`PeriodMap` at parameter ``p`` (cached)."""
        period = self.period if period is None else int(period)
        key = (float(p), period)
        pm = self._maps.get(key)
        if pm is None:
            template = None
            if self.param == OMEGA:
                template = next((m for (_, per), m in reversed(self._maps.items()) if per == period),
                                None)
            pm = PeriodMap(self.system_at(p), self.omega_at(p), period, self.integrator, self.param,
                           template, jacobian=self.jacobian)
            self._maps[key] = pm
            while len(self._maps) > FLOW_CACHE:
                self._maps.popitem(last=False)
        else:
            self._maps.move_to_end(key)
        return pm

    def with_period(self, period):
        """The same family for another period ``P`` (shares nothing)."""
        return ParameterFamily(self.system, self.param, self.omega, period, self.integrator,
                               self.jacobian)
