"""Time-domain simulation of a :class:`~hbgear.model.system.System`.

The first-order form ``x = [q, q']`` is integrated by DOP853 with the
dead-zone switching instants located exactly (see :mod:`hbgear.timedomain._dop853`),
on the compiled path when numba is installed and through ``solve_ivp``
otherwise (:mod:`hbgear.timedomain.backend`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

# float64 numbers per output sample that simulate holds: the states (2n), one more buffer of
# the same shape while the kernel's output is copied out, and tau
def _trajectory_bytes(k, n):
    return 8.0 * k * (2 * 2 * n + 1)

from ..model.params import check_int, check_omega
from ..model.system import cached_on
from .. import _backend
from .._memory import check_memory
from ..errors import INTEGRATION_FAILED, SUCCESS, IntegrationError
from . import _dop853, _scipy_path, backend
from ._dop853 import (STATUS_CHATTER, STATUS_MAX_STEPS, STATUS_NONFINITE, STATUS_OK,
                      STATUS_STEP_TOO_SMALL)


def initial_regions(y, sw_w, sw_gap, reg):
    """:func:`hbgear.timedomain._dop853.initial_regions`, compiled once the kernel is
    (the module attribute is replaced then)."""
    _dop853.initial_regions(y, sw_w, sw_gap, reg)

DEFAULT_RTOL = 1e-10       # gives ~1e-8 global accuracy over hundreds of periods (BENCHMARKS.md)
DEFAULT_ATOL = 1e-12
MAX_STEP_FRACTION = 0.125  # at most T/8 per step, so that the cubic test sees every crossing
MAX_STEPS_PER_PERIOD = 100_000  # a runaway guard, far above the ~30 steps a period takes
GRID_STEPS = 16            # propagator steps per period: T/16 keeps the Hermite exit test reliable
PROPAGATOR_RTOL = 1e-12    # tolerance the step propagators are computed to: their entries agree
                           # with a 1e-13 build to ~1e-14, for a quarter fewer kernel steps
GRID_TOL = 1e-9            # relative tolerance for an instant to count as a grid point
SHARED_GRIDS = 4           # frequencies whose grid propagators a System keeps for its flows
DENSE_SWITCHING = True     # the grid's switching steps by the interpolated flows where they
                           # fit (hbgear.timedomain._propagator.dense_step), else the kernel

STATUS_MESSAGES = {
    STATUS_OK: "integration finished",
    STATUS_MAX_STEPS: "too many steps (the solution may be unbounded)",
    STATUS_STEP_TOO_SMALL: "step size fell below the floating-point resolution",
    STATUS_NONFINITE: "the solution became non-finite",
    STATUS_CHATTER: "the dead-zone switching chatters (repeated switches with no progress)",
}


def integration_error(code, t):
    """The :class:`~hbgear.errors.IntegrationError` of the integrator's ``code`` at ``t``."""
    return IntegrationError(code, t, f"{STATUS_MESSAGES.get(code, 'failed')} at tau = {t:.6g}")


@dataclass(frozen=True)
class IntegratorOptions:
    """Tolerances and limits of the time integrator.

    Parameters
    ----------
    rtol, atol : float
        Local error tolerances of DOP853.
    max_step_fraction : float
        Largest step as a fraction of the excitation period.
    backend : {"numba", "scipy"} or None
        ``None`` takes the active backend (:func:`hbgear._backend.get_backend`).
    propagator : bool
        On the compiled path, advance piecewise-linear systems with one dead
        zone by precomputed grid propagators (:mod:`hbgear.timedomain._propagator`)
        whenever the start, the end and the outputs lie on the grid.
    """

    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    max_step_fraction: float = MAX_STEP_FRACTION
    backend: str | None = None
    propagator: bool = True

    def __post_init__(self):
        for name in ("rtol", "atol", "max_step_fraction"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")
        if self.rtol < 1e-14:
            raise ValueError(f"rtol must be >= 1e-14 (below machine resolution), got {self.rtol!r}")
        if self.backend is not None and self.backend not in _backend.BACKENDS:
            raise ValueError(f"backend must be one of {_backend.BACKENDS} or None, got {self.backend!r}")


def forcing_slots(system, I):
    """The forcing's slots in the packed ``P`` (layout ``I``), their ``Omega`` powers and
    their values at ``Omega = 1`` (``M^-1 cos`` and ``M^-1 sin`` of every harmonic)."""
    k = _dop853
    n = system.ndof
    Minv = np.linalg.inv(system.M)
    ofc, ofs = int(I[k.I_OFC]), int(I[k.I_OFS])
    index, power, value = [], [], []
    for i, h in enumerate(system.harmonics):
        for o, v in ((ofc, Minv @ h.cos), (ofs, Minv @ h.sin)):
            index.append(np.arange(o + i * n, o + (i + 1) * n))
            power.append(np.full(n, float(h.omega_power)))
            value.append(v)
    if not index:
        return np.zeros(0, dtype=np.int64), np.zeros(0), np.zeros(0)
    return np.concatenate(index), np.concatenate(power), np.concatenate(value)


def packed(system, omega):
    """:func:`hbgear.timedomain.backend.pack` of ``system`` at ``omega``: the system's
    first packing (kept on it) with the forcing and ``Omega`` moved to ``omega``
    (:meth:`Flow.at_omega`'s patch), or the packing itself at that first frequency.
    Returns fresh ``P`` and ``I`` (a flow writes its regions and scratch into them)."""
    first = system.__dict__.get("_first_packing")
    if first is None:
        P, I, sw_w, sw_gap = backend.pack(system, omega)
        index, power, value = forcing_slots(system, I)
        object.__setattr__(system, "_first_packing",
                           (omega, P.copy(), I.copy(), sw_w, sw_gap, index, power, value))
        return P, I, sw_w, sw_gap
    omega0, P0, I0, sw_w, sw_gap, index, power, value = first
    P, I = P0.copy(), I0.copy()
    if omega != omega0:
        P[index] = omega ** power * value
        P[int(I[_dop853.I_OMEGA])] = omega
    return P, I, sw_w, sw_gap


class Flow:
    """The flow of ``system`` at frequency ``omega``, advanced segment by segment.

    It keeps the dead-zone regions and the step size between calls, so a long
    run split into periods costs no more than one call.

    Parameters
    ----------
    system : System
    omega : float
    options : IntegratorOptions
    ncol : int
        Number of tangent vectors integrated alongside the state (variational
        equations); 0 for the state only.
    sensitivity : None, "omega" or str
        Make the last tangent column (index ``ncol - 1``) the sensitivity
        ``s = dx/dp`` to ``Omega`` or to the parameter of that name in
        ``system.params``: it obeys ``s' = F_x s + F_p`` (start it at zero).
        For ``Omega``, ``F_p`` is analytic (forcing amplitudes ``Omega^k`` and
        the phases ``l Omega t``, at fixed ``t``). For another parameter the
        derivatives of the packed model arrays are central differences of the
        model rebuilt at ``p -+ h`` (exact for parameters that enter linearly;
        :func:`hbgear.timedomain.backend.parameter_derivative`) and ``F_p`` is
        formed from them analytically, region by region.
    grid_tangents : bool
        Carry plain tangent columns on the grid-propagator path too (when
        that path applies). The propagators cost about 25 periods of a
        monodromy to build once per frequency, so this pays for long runs at
        one frequency (a Lyapunov exponent, a long-period orbit); a single
        monodromy at each new frequency is cheaper on the kernel.
    """

    def __init__(self, system, omega, options=None, ncol=0, sensitivity=None, grid_tangents=False):
        self.system = system
        self.omega = check_omega(omega)
        self.options = options or IntegratorOptions()
        self.period = 2 * math.pi / self.omega
        self.ncol = int(ncol)
        self.P, self.I, self.sw_w, self.sw_gap = packed(system, self.omega)
        self.sensitivity = sensitivity
        if sensitivity is not None:
            if self.ncol < 1:
                raise ValueError(f"a sensitivity needs ncol >= 1 (it is the last column), got {ncol!r}")
            if sensitivity == "omega":
                dP = backend.omega_derivative(system, self.omega, self.P, self.I)
            else:
                dP = backend.parameter_derivative(system, self.omega, sensitivity, self.P, self.I)
            self.P, self.I = backend.with_sensitivity(self.P, self.I, dP, self.ncol - 1,
                                                      sensitivity == "omega")
        self.regions = backend.regions_view(self.I)
        self.backend = self.options.backend or _backend.get_backend()
        if self.backend == "numba":
            self._integrate = backend.kernel().integrate
        else:
            self._integrate = _scipy_path.integrate
        self.n = system.ndof
        self.obs = system.mesh.dof if system.mesh is not None else 0
        self.h = self.period / 50
        self.counters = np.zeros(4, dtype=np.int64)
        self._fresh = True
        # the grid propagators need a piecewise-linear model with one switching surface and
        # no friction; tangent columns ride along, a parameter-sensitivity column does not
        # (see _propagator). A flow built with tangent columns uses the grid only when asked:
        # its state-only sibling of with_columns(0) then follows it, see grid_tangents.
        self.grid_tangents = bool(grid_tangents)
        self._grid_model = (self.backend == "numba" and self.options.propagator
                            and self.sw_w.shape[0] == 1
                            and all(e.table.piecewise_linear for e in system.elements)
                            and not backend.has_friction(self.I)
                            and (self.ncol == 0 or self.grid_tangents))
        self._grid_ok = self._grid_usable(self.ncol)
        self._gridbox = [None]   # (Phi, c), shared by the flows of with_columns
        self.dt = self.period / GRID_STEPS
        self.split = None        # an invariant split of the linearisations (use_split)

    def use_split(self, split):
        """Build the grid propagators from fewer tangent columns.

        ``split`` (an :class:`hbgear.hb.reduction.ObservableSplit` or None) has ``basis``
        ``Qo`` (2n, o), orthonormal, and ``null_part(t)``: on the complement of ``Qo``
        every linearisation of the model is the time-invariant ``A_0``, whose flow
        ``null_part`` is exact, so each step propagator needs ``o`` tangent columns
        instead of ``2n`` (:func:`hbgear.timedomain._propagator.build`; 4 of 14 on
        the gear).  Kept by :meth:`with_columns` and :meth:`at_omega`.  Returns the flow."""
        self.split = split
        return self

    def _build_basis(self, nodes):
        """``(basis, null)`` of the propagator build: the split's ``Qo`` and its exact flow
        over the fractions ``nodes`` of a grid step (the last one 1), or the identity and
        zeros without a split."""
        n2 = 2 * self.n
        if self.split is None:
            return np.eye(n2), np.zeros((nodes.size, n2, n2))
        return (np.ascontiguousarray(self.split.basis),
                np.ascontiguousarray(self.split.null_parts(nodes * self.dt)))

    @property
    def size(self):
        return 2 * self.n * (1 + self.ncol)

    def with_columns(self, ncol):
        """A flow on the same packed model with ``ncol`` tangent columns.

        It shares the packed arrays (and so the regions: call :meth:`reset`
        before advancing a new state). A sensitivity column is integrated only
        while ``ncol`` reaches it, so ``with_columns(2n)`` of a flow built with
        ``ncol=2n+1, sensitivity=...`` gives the plain monodromy, and
        ``with_columns(0)`` the state alone.
        """
        other = object.__new__(Flow)
        other.__dict__.update(self.__dict__)
        other.ncol = int(ncol)
        if other.ncol < 0:
            raise ValueError(f"ncol must be >= 0, got {ncol!r}")
        other.counters = np.zeros(4, dtype=np.int64)
        other._fresh = True
        other._grid_ok = other._grid_usable(other.ncol)
        return other

    def _grid_usable(self, ncol):
        return self._grid_model and (ncol == 0 or (self.grid_tangents and not self._sensitive(ncol)))

    def _sensitive(self, ncol):
        """Whether ``ncol`` columns reach the parameter-sensitivity column."""
        return self.sensitivity is not None and ncol >= int(self.I[_dop853.I_SENS])

    def at_omega(self, omega):
        """The same flow (options, columns, sensitivity) at another frequency.

        Only the ``Omega``-dependent blocks of the packed arrays are patched
        (forcing amplitudes ``Omega^k``, their derivatives for an ``"omega"``
        sensitivity, and ``Omega`` itself), which is much cheaper than packing
        the model again; the result equals ``Flow(system, omega, ...)``.
        """
        self._forcing_base()                       # computed once, shared by the copies
        other = object.__new__(Flow)
        other.__dict__.update(self.__dict__)
        other.P, other.I = self.P.copy(), self.I.copy()
        other.regions = other.I[self._region_slice]
        other.counters = np.zeros(4, dtype=np.int64)
        return other.retarget(omega)

    def retarget(self, omega):
        """Move this flow to another frequency in place (as :meth:`at_omega`, without
        copying the packed arrays: for a flow used at one frequency after another).
        Returns the flow."""
        omega = check_omega(omega)
        self.omega, self.period = omega, 2 * math.pi / omega
        self.dt = self.period / GRID_STEPS
        self.h = self.period / 50
        self._fresh, self._gridbox = True, [None]
        index, power, value, dindex, dpower, dvalue = self._forcing_base()
        self.P[index] = omega ** power * value
        if dindex is not None:
            self.P[dindex] = omega ** dpower * dvalue
        self.P[self._omega_slot] = omega
        return self

    def _forcing_base(self):
        """The forcing's slots in ``P`` with their ``Omega`` powers and their values at
        ``Omega = 1`` (``M^-1 cos`` and ``M^-1 sin`` of every harmonic), the slots of
        their derivatives for an ``"omega"`` sensitivity (or None), and the derivatives'
        powers and values at ``Omega = 1``; cached."""
        if "_fbase" not in self.__dict__:
            k = _dop853
            index, power, value = forcing_slots(self.system, self.I)
            dindex = index + int(self.I[k.I_ODP]) if self.sensitivity == "omega" else None
            # d(Omega^k v)/dOmega = k Omega^(k - 1) v (zero for k = 0)
            self._fbase = (index, power, value, dindex, np.maximum(power - 1, 0), power * value)
            o = int(self.I[k.I_REG])
            self._region_slice = slice(o, o + int(self.I[k.I_NS]))
            self._omega_slot = int(self.I[k.I_OMEGA])
        return self._fbase

    def field(self, t, x):
        """The vector field ``F(t, x)`` of the state ``x``, shape (2n,), with the
        regions taken from ``x`` (the stored regions are left as they were)."""
        x = np.ascontiguousarray(x, dtype=float)
        if x.shape != (2 * self.n,):
            raise ValueError(f"x must have shape ({2 * self.n},), got {x.shape}")
        saved = self.regions.copy()
        initial_regions(x, self.sw_w, self.sw_gap, self.regions)
        out = np.empty(2 * self.n)
        kernel = backend.kernel() if self.backend == "numba" else _dop853
        if backend.has_friction(self.I):
            kernel.friction_piece(float(t), self.P, self.I)
        kernel.full_rhs(float(t), x, out, self.P, self.I, 0, False, backend.has_friction(self.I))
        self.regions[:] = saved
        return out

    def region_times(self):
        """Time spent in regions -1, 0, +1 of every switching surface since the last
        :meth:`reset_region_times`: an array of shape (ns, 3), located switching instants
        included exactly (the duty coefficients NMDC and BMDC)."""
        o = int(self.I[_dop853.I_OACC])
        return self.P[o:o + 3 * self.sw_w.shape[0]].reshape(-1, 3).copy()

    def reset_region_times(self):
        o = int(self.I[_dop853.I_OACC])
        self.P[o:o + 3 * self.sw_w.shape[0]] = 0.0

    def switch_index(self, direction, gap):
        """Index of the switching surface reading ``direction`` with half-gap ``gap``
        (a dead zone), or -1."""
        w = np.asarray(direction, dtype=float)
        for s in range(self.sw_w.shape[0]):
            if self.sw_gap[s] == gap and np.array_equal(self.sw_w[s], w):
                return s
        return -1

    def reset(self, y):
        """Take the regions from state ``y`` (call after setting a new state by hand)."""
        initial_regions(np.asarray(y, dtype=float), self.sw_w, self.sw_gap, self.regions)
        self._fresh = False

    def advance(self, y, t0, t1, t_out=None, extremes=None):
        """Integrate ``y`` from ``t0`` to ``t1``.

        Parameters
        ----------
        y : array_like, shape (m,)
            State (plus tangent columns when ``ncol > 0``).
        t_out : array_like, shape (k,), optional
            Output instants in ``[t0, t1]``.
        extremes : ndarray, shape (2,), optional
            Running ``[min, max]`` of ``lam``, updated in place.

        Returns
        -------
        y1 : ndarray, shape (m,)
        y_out : ndarray, shape (k, m)
        """
        y = np.array(y, dtype=float)
        if y.shape != (self.size,):
            raise ValueError(f"state must have shape ({self.size},), got {y.shape}")
        if not np.isfinite(y).all():
            raise ValueError("state must be finite")
        if self._fresh:
            self.reset(y)
        if t_out is None:           # no output: the empty arrays of this size, made once
            empty = self.__dict__.get("_no_output")
            if empty is None or empty[1].shape[1] != y.size:
                empty = self._no_output = (np.zeros(0), np.zeros((0, y.size)))
            t_out, y_out = empty
        else:
            t_out = np.ascontiguousarray(t_out, dtype=float)
            y_out = np.zeros((t_out.size, y.size))
        track = extremes is not None
        if self._grid_ok:
            grid = self._on_grid(t0, t1, t_out)
            if grid is not None:
                return self._advance_grid(y, grid, t_out, y_out, extremes)
        ext = extremes if track else np.array([np.inf, -np.inf])
        opts = self.options
        max_steps = int(MAX_STEPS_PER_PERIOD * max(1.0, (t1 - t0) / self.period))
        args = (self.P, self.I, y, float(t0), float(t1), self.ncol, opts.rtol, opts.atol, self.h,
                opts.max_step_fraction * self.period, t_out, y_out, self.obs if track else -1,
                ext, self.sw_w, self.sw_gap, max_steps, self.counters)
        if self.I[_dop853.I_FRIC] > 0:                  # (backend.has_friction)
            status, h = self._integrate(*args, self._sensitive(self.ncol), True)
        elif self.sensitivity is not None and self._sensitive(self.ncol):
            status, h = self._integrate(*args, True)
        else:
            status, h = self._integrate(*args)
        if status != STATUS_OK:
            raise integration_error(status, t0)
        self.h = h
        return y, y_out

    def _on_grid(self, t0, t1, t_out):
        """Grid indices ``(k0, nsteps, out_index)`` when everything lies on the grid, else None."""
        k0, k1 = float(t0) / self.dt, float(t1) / self.dt
        r0, r1 = round(k0), round(k1)
        if (abs(k0 - r0) > GRID_TOL * max(1.0, abs(k0))
                or abs(k1 - r1) > GRID_TOL * max(1.0, abs(k1))):
            return None
        if t_out.size == 0:
            return r0, r1 - r0, np.zeros(0, dtype=np.int64)
        k = t_out / self.dt
        ki = np.rint(k)
        if np.any(np.abs(k - ki) > GRID_TOL * np.maximum(1.0, np.abs(k))):
            return None
        return r0, r1 - r0, ki.astype(np.int64) - r0

    def _shared_grid(self, prop):
        """The grid propagators of this model, frequency and split: built once and shared by
        every flow of the same ``System`` object (a seed's transient, its shooting solve and
        the period maps at one frequency all read them).  Each system keeps the last
        ``SHARED_GRIDS`` frequencies' propagators."""
        cache = cached_on(self.system, "_grid_propagators", lambda s: {})
        key = (self.omega, 0 if self.split is None else id(self.split))
        box = cache.get(key)
        if box is not None:
            return box
        n2 = 2 * self.n
        d1 = prop.DENSE_NODES.size
        basis, null = self._build_basis(prop.DENSE_NODES)
        m = n2 * (basis.shape[1] + 1)
        steps = (3, GRID_STEPS)
        box = (np.zeros((*steps, n2, n2)), np.zeros((*steps, n2)), np.zeros(3, dtype=np.int64),
               (np.zeros((*steps, d1, n2, n2)), np.zeros((*steps, d1, n2)),
                np.zeros((*steps, d1, n2)), np.zeros((*steps, d1)), np.zeros(3, dtype=np.int64),
                np.zeros(3), np.zeros((*steps, d1, m)), basis, null,
                np.zeros(steps, dtype=np.int64), np.zeros(3, dtype=np.int64)))
        cache[key] = box
        while len(cache) > SHARED_GRIDS:
            cache.pop(next(iter(cache)))
        return box

    def _advance_grid(self, y, grid, t_out, y_out, ext):
        prop = backend.propagator()
        if self._gridbox[0] is None:
            self._gridbox[0] = self._shared_grid(prop)
        Phi, c, have, dense = self._gridbox[0]
        D, Dc, WD, WDc, dense_ok, fit, Yn, basis, null, assembled, progress = dense
        k0, nsteps, out_index = grid
        obs = self.obs if ext is not None else -1
        if ext is None:     # not tracked (obs < 0): the kernel neither reads nor writes it
            ext = _UNTRACKED
        hbox = np.array([min(self.h, self.dt)])
        opts = self.options
        base, first = 0, 0   # steps done; outputs before ``first`` are written
        while True:
            status = prop.propagate(Phi, c, y, int(k0 + base), int(nsteps - base), self.P,
                                    self.I, self.sw_w, self.sw_gap, opts.rtol, opts.atol,
                                    self.dt, hbox,
                                    out_index[first:] - base if base else out_index,
                                    y_out[first:] if first else y_out, obs,
                                    ext, self.counters, self.ncol, have, progress, D, Dc, WD,
                                    WDc, dense_ok, Yn, basis, null, assembled)
            if status != prop.STATUS_NEED_REGION:
                break
            # the next step starts in (or switches often into) a region not built yet: build
            # it, resume from there
            base += int(progress[0])
            first = int(np.searchsorted(out_index, base, side="left"))
            region = int(progress[1])
            saved = self.regions.copy()
            st = prop.build(self.P, self.I, GRID_STEPS, self.dt, PROPAGATOR_RTOL,
                            PROPAGATOR_RTOL * 1e-2, self.counters, Phi, c, region, basis,
                            null, Yn, Dc, WD, WDc, self.sw_w, fit, assembled)
            self.regions[:] = saved
            if st != STATUS_OK:
                raise integration_error(st, float((k0 + base) * self.dt))
            have[region + 1] = 1
            dense_ok[region + 1] = DENSE_SWITCHING and fit[region + 1] <= prop.DENSE_FIT_TOL
        if status != STATUS_OK:
            raise integration_error(status, float(k0 * self.dt))
        self.h = float(hbox[0])
        return y, y_out


_UNTRACKED = np.array([np.inf, -np.inf])   # the extremes of a grid run that tracks none

STATIC_ITER = 10   # region updates of the static equilibrium with several dead zones


def static_state(system):
    """The static equilibrium with every dead zone engaged (``|u| > b``), on the
    side its load pushes it to (first guess: the positive side; the sides are
    then updated from the solution, up to ``STATIC_ITER`` times), or zeros where
    the stiffness is singular.

    Returns
    -------
    ndarray, shape (2n,)
    """
    n = system.ndof
    dz = [e for e in system.elements if e.kind == "deadzone"]
    side = np.ones(len(dz))
    q = np.zeros(n)
    for _ in range(STATIC_ITER if len(dz) > 1 else 1):
        K = system.K.copy()
        F = system.mean_force.copy()
        for e, r in zip(dz, side):
            K = K + e.modulation.mean * np.outer(e.vector, e.direction)
            F = F + r * e.modulation.mean * e.gap * e.vector
        try:
            q = np.linalg.solve(K, F)
        except np.linalg.LinAlgError:
            q = np.zeros(n)
            break
        # a spring found in tension belongs on the other side
        new = np.array([1.0 if q @ e.direction - r * e.gap >= 0 else -1.0
                        for e, r in zip(dz, side)])
        if np.array_equal(new, side):
            break
        side = new
    if not np.all(np.isfinite(q)):
        q = np.zeros(n)
    return np.concatenate([q, np.zeros(n)])


@dataclass
class Trajectory:
    """Samples of a simulation.

    Attributes
    ----------
    tau : ndarray, shape (k,)
    x : ndarray, shape (k, 2n)
        States ``[q, q']`` at ``tau``.
    state : ndarray, shape (2n,)
        Final state.
    lam_min, lam_max : float
        Extremes of ``lam`` over the run (located between samples).
    success : bool
    status : int
        ``hbgear.errors.SUCCESS`` or ``INTEGRATION_FAILED`` (the message names the
        integrator's reason).
    message : str
    nsteps, nevents : int
    """

    tau: np.ndarray
    x: np.ndarray
    state: np.ndarray
    lam_min: float
    lam_max: float
    omega: float
    success: bool = True
    status: int = 0
    message: str = "integration finished"
    nsteps: int = 0
    nevents: int = 0
    dof_names: tuple = field(default=())

    def coordinate(self, name):
        """The samples of coordinate ``name`` (e.g. ``"lam"`` or ``"x1"``)."""
        if name not in self.dof_names:
            raise ValueError(f"coordinate must be one of {self.dof_names}, got {name!r}")
        return self.x[:, self.dof_names.index(name)]


def simulate(system, omega, x0=None, *, periods=50, t0=0.0, samples_per_period=64,
             options=None):
    """Integrate ``system`` at ``omega`` for ``periods`` excitation periods.

    Parameters
    ----------
    system : System
    omega : float
        Excitation frequency ``Omega`` (> 0).
    x0 : array_like, shape (2n,), optional
        Initial state ``[q, q']``; default the static equilibrium.
    periods : int
        Number of periods ``T = 2 pi / Omega``.
    samples_per_period : int
        Uniform output samples per period (the end point is included).
    options : IntegratorOptions, optional

    Returns
    -------
    Trajectory
    """
    omega = check_omega(omega)
    periods = check_int("periods", periods, 1)
    samples_per_period = check_int("samples_per_period", samples_per_period, 1)
    n = system.ndof
    k = periods * samples_per_period + 1
    need = _trajectory_bytes(k, n)
    name, value = (("samples_per_period", samples_per_period) if samples_per_period > periods
                   else ("periods", periods))
    check_memory(name, value, need, f"the {k} output samples of the trajectory, "
                 f"periods={periods} x samples_per_period={samples_per_period}")
    x0 = static_state(system) if x0 is None else np.asarray(x0, dtype=float)
    if x0.shape != (2 * n,):
        raise ValueError(f"x0 must have shape ({2 * n},), got {x0.shape}")
    flow = Flow(system, omega, options)
    T = flow.period
    t1 = t0 + periods * T
    tau = t0 + T * np.arange(periods * samples_per_period + 1) / samples_per_period
    tau[-1] = t1
    ext = np.array([np.inf, -np.inf])
    try:
        state, x = flow.advance(x0, t0, t1, tau, ext)
        ok, status, msg = True, SUCCESS, STATUS_MESSAGES[STATUS_OK]
    except IntegrationError as err:
        state, x = np.full(2 * n, np.nan), np.full((tau.size, 2 * n), np.nan)
        ok, status, msg = False, INTEGRATION_FAILED, str(err)
    return Trajectory(tau, x, state, float(ext[0]), float(ext[1]), omega, ok, status, msg,
                      int(flow.counters[0]), int(flow.counters[2]), system.dof_names)
