"""The generic second-order system every engine of hbgear works on.

.. math::

    M q'' + C q' + K q + \\sum_e n_e\\, m_e(\\tau)\\, g_e(w_e \\cdot q) = F(\\tau)

Each nonlinear element ``e`` acts along a direction ``w_e`` (it reads the
scalar ``u = w_e . q``), produces the scalar force ``m_e(tau) g_e(u)`` and
feeds it back along ``n_e``.  ``m_e`` is a modulation that is periodic in the
excitation, ``m(tau) = m0 + sum_l c_l cos(l Omega tau + phi_l)``, which carries
the time-varying mesh stiffness (and the Mathieu parametric term).  ``g_e`` is
one of

- ``"deadzone"``: the backlash ``f(u)`` of the mesh with half-gap ``b`` (zero for
  ``|u| <= b``, ``u -+ b`` outside);
- ``"cubic"``: ``u**3`` (Duffing);
- ``"linear"``: ``u`` (a parametric linear stiffness such as Mathieu's);
- ``"unilateral"``: ``max(u - b, 0)``, a one-sided contact with gap ``b``
  (NLvib's example 03; the time integrator treats it as a one-sided switching surface).

Optionally a :class:`Friction` term adds the tooth friction of the dimensional bevel
pair, ``mu (A(tau) v_A + beta(tau) v_B) F_n`` with the normal load
``F_n = sum_e m_e g_e + d . q'`` read from some of the elements; ``A`` and
``beta`` are piecewise linear in the mesh phase and switch at known instants.

The excitation ``F(tau)`` is a mean plus harmonics of ``Omega``, each with
an optional power of ``Omega`` in its amplitude (the transmission error enters
as ``f_e Omega^2 cos(Omega tau)``).

The 7-DOF gear, Duffing, the one-DOF spur gear and the Mathieu equation are
instances (``hbgear.model.gear`` and ``hbgear.model.testbeds``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import elements as _elements

ELEMENT_KINDS = _elements.ELEMENT_KINDS   # the kinds' names, by code (the element table)


# Samples per harmonic order of the grid on which modulation_minimum looks for the minimum
# before its Newton refinement: a trigonometric polynomial of order L has at most 2L minima,
# so 64 L samples bracket each of them by many points.
MODULATION_GRID_PER_ORDER = 64
MODULATION_NEWTON_STEPS = 6   # quadratic convergence from the grid point: far below round-off


def cached_on(system, key, compute):
    """``compute(system)``, computed once per system and kept on it under ``key`` (a system
    is immutable, so a result derived from it stays valid; None is kept too)."""
    found = system.__dict__.get(key, _MISSING)
    if found is _MISSING:
        found = compute(system)
        object.__setattr__(system, key, found)
    return found


_MISSING = object()


def modulation_minimum(mean, harmonics):
    """The minimum over one period of ``mean + sum_l a_l cos(l theta + phi_l)``.

    Parameters
    ----------
    mean : float
    harmonics : sequence of (int, float, float)
        ``(order, amplitude, phase)`` triples.

    Returns
    -------
    float
        The minimum, from a grid of ``MODULATION_GRID_PER_ORDER`` samples per
        order refined by Newton's method on the derivative (exact to round-off).
    """
    terms = [(int(o), float(a), float(p)) for o, a, p in harmonics if a != 0]
    if not terms:
        return float(mean)
    order = np.array([t[0] for t in terms], dtype=float)
    amp = np.array([t[1] for t in terms])
    phase = np.array([t[2] for t in terms])

    def value(theta):
        return mean + np.cos(np.multiply.outer(theta, order) + phase) @ amp

    n = MODULATION_GRID_PER_ORDER * int(order.max())
    grid = 2 * np.pi * np.arange(n) / n
    vals = value(grid)
    k = int(np.argmin(vals))
    best = float(vals[k])
    theta, h = grid[k], 2 * np.pi / n
    for _ in range(MODULATION_NEWTON_STEPS):
        arg = order * theta + phase
        d1 = -np.sum(amp * order * np.sin(arg))
        d2 = -np.sum(amp * order ** 2 * np.cos(arg))
        if d2 <= 0:
            break
        theta = float(np.clip(theta - d1 / d2, grid[k] - h, grid[k] + h))
    return min(best, float(value(np.array([theta]))[0]))


def _vector(name, value, n=None):
    arr = np.array(value, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape != (n,)):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Modulation:
    """A periodic factor ``m(tau) = mean + sum_l amp_l cos(order_l Omega tau + phase_l)``.

    Parameters
    ----------
    mean : float
    harmonics : tuple of (int, float, float)
        ``(order, amplitude, phase)`` triples, order >= 1.

    Notes
    -----
    A modulation with a nonzero mean is a factor on an element's force (a
    stiffness, for the piecewise-linear kinds): :class:`Element` refuses one that
    changes sign over the period.  A zero-mean modulation is a variation added to
    a constant term elsewhere (the gear's ``(k - 1) f(lam)``, the Mathieu
    equation's ``eps cos(Omega t) x`` next to ``delta`` in ``K``) and may take
    both signs; a mesh's full stiffness (:attr:`MeshInfo.stiffness`) must stay
    positive (:class:`System` checks it).
    """

    mean: float = 1.0
    harmonics: tuple = ()

    def __post_init__(self):
        try:
            mean = float(self.mean)
        except (TypeError, ValueError):
            raise ValueError(f"modulation mean must be a real number, got {self.mean!r}") from None
        if not np.isfinite(mean):
            raise ValueError(f"modulation mean must be finite, got {self.mean!r}")
        terms = tuple((int(o), float(a), float(p)) for o, a, p in self.harmonics)
        for o, a, p in terms:
            if o < 1:
                raise ValueError(f"modulation harmonic order must be >= 1, got {o}")
            if not (np.isfinite(a) and np.isfinite(p)):
                raise ValueError(f"modulation harmonics must be finite, got {(o, a, p)!r}")
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "harmonics", terms)

    def minimum(self):
        """The smallest value of ``m(tau)`` over a period (:func:`modulation_minimum`)."""
        return modulation_minimum(self.mean, self.harmonics)

    def maximum(self):
        """The largest value of ``m(tau)`` over a period."""
        return -modulation_minimum(-self.mean, [(o, -a, p) for o, a, p in self.harmonics])

    def __call__(self, tau, omega):
        tau = np.asarray(tau, dtype=float)
        out = np.full(tau.shape, self.mean)
        for order, amp, phase in self.harmonics:
            out = out + amp * np.cos(order * omega * tau + phase)
        return out

    @property
    def is_constant(self):
        return not self.harmonics


@dataclass(frozen=True, eq=False)
class Element:
    """One nonlinear element ``n m(tau) g(w . q)``.

    The characteristic ``g`` is the one of the kind's entry in the element table
    (:mod:`hbgear.model.elements`).

    Parameters
    ----------
    kind : {"deadzone", "cubic", "linear", "unilateral"}
    direction : array_like, shape (n,)
        ``w``: the element reads ``u = w . q``.
    vector : array_like, shape (n,)
        ``n``: the force enters the equations along this vector.
    gap : float
        Half-gap ``b`` of a dead zone, gap of a one-sided contact (ignored by the
        other kinds).
    modulation : Modulation
    """

    kind: str
    direction: np.ndarray
    vector: np.ndarray
    gap: float = 0.0
    modulation: Modulation = field(default_factory=Modulation)

    def __post_init__(self):
        _elements.kind(self.kind)                   # ValueError for an unknown kind
        object.__setattr__(self, "direction", _vector("direction", self.direction))
        object.__setattr__(self, "vector", _vector("vector", self.vector, self.direction.size))
        if self.table.has_gap and not self.gap > 0:
            raise ValueError(f"dead-zone gap b must be > 0, got {self.gap!r}")
        m = self.modulation
        if not isinstance(m, Modulation):
            raise ValueError(f"modulation must be a Modulation, got {m!r}")
        if m.mean > 0 and m.minimum() <= 0:
            raise ValueError(f"modulation of a {self.kind} element (a stiffness factor with mean "
                             f"{m.mean:g}) must stay > 0, got a minimum of {m.minimum():.6g} "
                             f"from harmonics {m.harmonics!r}")
        if m.mean < 0 and m.maximum() >= 0:
            raise ValueError(f"modulation of a {self.kind} element (a stiffness factor with mean "
                             f"{m.mean:g}) must stay < 0, got a maximum of {m.maximum():.6g} "
                             f"from harmonics {m.harmonics!r}")

    @property
    def table(self):
        """The kind's :class:`~hbgear.model.elements.ElementKind`."""
        return _elements.KINDS[self.kind]

    @property
    def code(self):
        """The kind's integer code (:mod:`hbgear.model.elements`)."""
        return self.table.code

    def g(self, u):
        """The static characteristic ``g(u)``, vectorised."""
        return self.table.g(u, self.gap)

    def dg(self, u):
        """The derivative ``g'(u)`` (one-sided value 0 on the dead-zone boundary)."""
        return self.table.dg(u, self.gap)

    def region(self, u):
        """The region of each ``u`` (-1, 0, +1; :mod:`hbgear.model.elements`)."""
        return self.table.region(u, self.gap)


@dataclass(frozen=True, eq=False)
class Harmonic:
    """One harmonic of the excitation: ``Omega^p (cos_ cos(l Omega tau) + sin_ sin(l Omega tau))``."""

    order: int
    cos: np.ndarray
    sin: np.ndarray
    omega_power: int = 0

    def __post_init__(self):
        if int(self.order) != self.order or self.order < 1:
            raise ValueError(f"harmonic order must be an integer >= 1, got {self.order!r}")
        object.__setattr__(self, "order", int(self.order))
        object.__setattr__(self, "cos", _vector("cos", self.cos))
        object.__setattr__(self, "sin", _vector("sin", self.sin, self.cos.size))


@dataclass(frozen=True, eq=False)
class Friction:
    """Tooth friction on the left-hand side of the equations (the friction model of the
    dimensional bevel pair, :mod:`hbgear.model.friction`).

    .. math::

        \\mu \\,[A(\\tau)\\, v_A + \\beta(\\tau)\\, v_B]\\, F_n, \\qquad
        F_n = \\sum_{e \\in E} m_e(\\tau) g_e(w_e \\cdot q) + d \\cdot q'

    ``A`` (the net sliding direction, in ``[-1, 1]``) and ``beta`` (the friction
    arm term) are piecewise linear in the mesh phase
    ``phi = frac(Omega tau / (2 pi))``: on piece ``k``, which starts at phase
    ``phases[k]``, ``A = signs[k]`` and ``beta = arms[k] + slopes[k] (phi - phases[k])``.
    They jump at the piece boundaries, which are known instants; the integrator
    steps exactly onto them.

    Parameters
    ----------
    mu : float
        Friction coefficient (>= 0).
    elements : tuple of int
        Indices of the system's elements whose forces ``m_e g_e`` make the
        elastic part of the normal load.
    damping : array_like, shape (n,)
        ``d``: the viscous part of the normal load is ``d . q'``.
    vector_a, vector_b : array_like, shape (n,)
        ``v_A`` and ``v_B``.
    phases : tuple of float
        Increasing piece starts in ``[0, 1)``, the first one 0.
    signs, arms, slopes : tuple of float
        ``A``, ``beta`` at the start and ``d beta / d phi`` of each piece.
    """

    mu: float
    elements: tuple
    damping: np.ndarray
    vector_a: np.ndarray
    vector_b: np.ndarray
    phases: tuple
    signs: tuple
    arms: tuple
    slopes: tuple

    def __post_init__(self):
        if not (np.isfinite(self.mu) and self.mu >= 0):
            raise ValueError(f"friction coefficient mu must be finite and >= 0, got {self.mu!r}")
        object.__setattr__(self, "elements", tuple(int(e) for e in self.elements))
        object.__setattr__(self, "damping", _vector("damping", self.damping))
        n = self.damping.size
        object.__setattr__(self, "vector_a", _vector("vector_a", self.vector_a, n))
        object.__setattr__(self, "vector_b", _vector("vector_b", self.vector_b, n))
        k = len(self.phases)
        if k < 1 or not all(len(getattr(self, f)) == k for f in ("signs", "arms", "slopes")):
            raise ValueError("phases, signs, arms and slopes must have the same length >= 1")
        ph = np.array(self.phases, dtype=float)
        if ph[0] != 0.0 or np.any(np.diff(ph) <= 0) or ph[-1] >= 1.0:
            raise ValueError(f"phases must increase from 0 within [0, 1), got {self.phases!r}")
        for f in ("phases", "signs", "arms", "slopes"):
            object.__setattr__(self, f, tuple(float(v) for v in getattr(self, f)))

    def piece(self, phase):
        """Index of the piece each phase (any real, taken modulo 1) lies on."""
        frac = np.mod(np.asarray(phase, dtype=float), 1.0)
        return np.searchsorted(np.array(self.phases), frac, side="right") - 1

    def coefficients(self, tau, omega):
        """``A(tau)`` and ``beta(tau)``, vectorised."""
        phase = np.asarray(tau, dtype=float) * omega / (2 * np.pi)
        k = self.piece(phase)
        frac = np.mod(phase, 1.0)
        A = np.array(self.signs)[k]
        beta = np.array(self.arms)[k] + np.array(self.slopes)[k] * (frac - np.array(self.phases)[k])
        return A, beta

    def breakpoints(self, t0, t1, omega):
        """The switching instants in ``[t0, t1]`` (the piece starts), increasing."""
        T = 2 * np.pi / omega
        c0, c1 = int(np.floor(t0 / T)) - 1, int(np.ceil(t1 / T)) + 1
        t = np.array([(c + p) * T for c in range(c0, c1 + 1) for p in self.phases])
        return t[(t >= t0) & (t <= t1)]


@dataclass(frozen=True)
class MeshInfo:
    """What the metrics (impact state, NMDC, BMDC, DLC: :mod:`hbgear.metrics`) read from a
    model about one mesh: which DOF is its ``lam``, the half-backlash, the mean load and the
    damping in the mesh force ``k(tau) f(lam) + 2 xi_h lam'``.

    The mesh coordinate is a DOF of the model: ``lam = q[dof]``, i.e. ``lam = w . q`` with
    the unit direction ``w`` of :meth:`direction`.
    """

    dof: int
    b: float
    f_m: float
    xi_h: float
    stiffness: Modulation = field(default_factory=Modulation)
    name: str = "lam"

    def direction(self, n):
        """``w``, shape (n,): the unit vector with ``lam = w . q``."""
        w = np.zeros(int(n))
        w[self.dof] = 1.0
        return w


@dataclass(frozen=True, eq=False)
class System:
    """``M q'' + C q' + K q + sum_e n_e m_e(tau) g_e(w_e . q) = F(tau)``.

    Parameters
    ----------
    M, C, K : array_like, shape (n, n)
        ``M`` need not be symmetric (the gear's is unit lower-triangular).
    elements : tuple of Element
    mean_force : array_like, shape (n,)
    harmonics : tuple of Harmonic
    dof_names : tuple of str
    name : str
    mesh : MeshInfo or None
        Present for gear models; the metrics need it.  With several meshes, the first
        one (``meshes[0]``).
    params : object
        The parameter dataclass the system was built from.
    builder : callable or None
        ``builder(params) -> System``, used by :meth:`replace`.
    friction : Friction or None
    meshes : tuple of MeshInfo
        Every mesh of a gear train, in model order (each its own ``lam`` DOF); defaults
        to ``(mesh,)`` for one mesh, and ``mesh`` defaults to ``meshes[0]``.  The
        metrics are computed per mesh and the impact state of the train is the most
        severe mesh state (:func:`hbgear.metrics.train_state`).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    elements: tuple
    mean_force: np.ndarray
    harmonics: tuple = ()
    dof_names: tuple = ()
    name: str = "system"
    mesh: MeshInfo | None = None
    params: object = None
    builder: object = None
    friction: Friction | None = None
    meshes: tuple = ()

    def __post_init__(self):
        mats = []
        for label in ("M", "C", "K"):
            arr = np.array(getattr(self, label), dtype=float)
            if arr.ndim != 2 or arr.shape[0] != arr.shape[1]:
                raise ValueError(f"{label} must be square, got shape {arr.shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{label} must be finite")
            arr.setflags(write=False)
            mats.append(arr)
            object.__setattr__(self, label, arr)
        n = mats[0].shape[0]
        if any(m.shape != (n, n) for m in mats):
            raise ValueError("M, C and K must have the same shape")
        object.__setattr__(self, "mean_force", _vector("mean_force", self.mean_force, n))
        object.__setattr__(self, "elements", tuple(self.elements))
        for e in self.elements:
            if e.direction.size != n:
                raise ValueError(f"element direction has size {e.direction.size}, system has {n} DOFs")
        object.__setattr__(self, "harmonics", tuple(self.harmonics))
        for h in self.harmonics:
            if h.cos.size != n:
                raise ValueError(f"excitation harmonic has size {h.cos.size}, system has {n} DOFs")
        if not self.dof_names:
            object.__setattr__(self, "dof_names", tuple(f"q{i}" for i in range(n)))
        if abs(np.linalg.det(mats[0])) < 1e-14:
            raise ValueError("M is singular")
        meshes = tuple(self.meshes)
        if not meshes and self.mesh is not None:
            meshes = (self.mesh,)
        if meshes and self.mesh is None:
            object.__setattr__(self, "mesh", meshes[0])
        if meshes and meshes[0] != self.mesh:
            raise ValueError("mesh must be the first of meshes")
        object.__setattr__(self, "meshes", meshes)
        for i, ms in enumerate(meshes):
            if not isinstance(ms, MeshInfo):
                raise ValueError(f"meshes[{i}] must be a MeshInfo, got {ms!r}")
            if not 0 <= int(ms.dof) < n:
                raise ValueError(f"mesh {i} ({ms.name}) reads DOF {ms.dof}, system has {n} DOFs")
            if ms.stiffness.minimum() <= 0:
                raise ValueError(f"mesh stiffness must stay > 0 over the period, got a minimum of "
                                 f"{ms.stiffness.minimum():.6g} (mean {ms.stiffness.mean:g},"
                                 f" harmonics {ms.stiffness.harmonics!r}) for mesh {i} ({ms.name})")
        fr = self.friction
        if fr is not None:
            if fr.damping.size != n:
                raise ValueError(f"friction vectors have size {fr.damping.size}, system has {n} DOFs")
            if any(not 0 <= e < len(self.elements) for e in fr.elements):
                raise ValueError(f"friction elements {fr.elements} must index the system's "
                                 f"{len(self.elements)} elements")

    @property
    def ndof(self):
        return self.M.shape[0]

    def replace(self, **overrides):
        """The same model with some parameters changed (validated)."""
        if self.builder is None or self.params is None:
            raise ValueError(f"system {self.name!r} was not built from parameters")
        return self.builder(self.params.replace(**overrides))

    def excitation(self, omega):
        """Excitation coefficients at frequency ``omega``.

        Returns
        -------
        mean : ndarray, shape (n,)
        orders : ndarray of int, shape (L,)
        cos, sin : ndarray, shape (L, n)
        """
        n = self.ndof
        orders = np.array([h.order for h in self.harmonics], dtype=np.int64)
        fc = np.zeros((len(self.harmonics), n))
        fs = np.zeros((len(self.harmonics), n))
        for i, h in enumerate(self.harmonics):
            scale = omega ** h.omega_power
            fc[i] = scale * h.cos
            fs[i] = scale * h.sin
        return self.mean_force.copy(), orders, fc, fs

    def force(self, tau, omega):
        """``F(tau)``, shape ``tau.shape + (n,)``."""
        tau = np.asarray(tau, dtype=float)
        mean, orders, fc, fs = self.excitation(omega)
        out = np.broadcast_to(mean, tau.shape + (self.ndof,)).copy()
        for l, c, s in zip(orders, fc, fs):
            ph = l * omega * tau[..., None]
            out += c * np.cos(ph) + s * np.sin(ph)
        return out

    def nonlinear_force(self, q, tau, omega):
        """``sum_e n_e m_e(tau) g_e(w_e . q)`` for states ``q`` of shape (..., n)."""
        q = np.asarray(q, dtype=float)
        tau = np.asarray(tau, dtype=float)
        out = np.zeros(np.broadcast_shapes(q.shape, tau.shape + (self.ndof,)))
        for e in self.elements:
            u = q @ e.direction
            out += (e.modulation(tau, omega) * e.g(u))[..., None] * e.vector
        return out

    def friction_force(self, q, qd, tau, omega):
        """The friction term ``mu (A v_A + beta v_B) F_n`` (zeros without friction),
        for states ``q, qd`` of shape (..., n)."""
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        tau = np.asarray(tau, dtype=float)
        shape = np.broadcast_shapes(q.shape, tau.shape + (self.ndof,))
        fr = self.friction
        if fr is None or fr.mu == 0:
            return np.zeros(shape)
        fn = qd @ fr.damping
        for i in fr.elements:
            e = self.elements[i]
            fn = fn + e.modulation(tau, omega) * e.g(q @ e.direction)
        A, beta = fr.coefficients(tau, omega)
        return fr.mu * fn[..., None] * (A[..., None] * fr.vector_a + beta[..., None] * fr.vector_b)

    def linear_eigenvalues(self, contact=True):
        """Eigenvalues of the linearised, unmodulated system.

        ``contact=True`` takes every dead zone as engaged (slope 1),
        ``contact=False`` as open (slope 0).  Modulations enter with their mean.
        """
        K = self.K.copy()
        for e in self.elements:
            # g' at u = 0 on the contact region (the highest) or on the open one
            r = max(e.table.regions) if contact else _elements.REGION_OPEN
            slope = float(e.table.piece(0.0, r, e.gap)[1])
            K = K + slope * e.modulation.mean * np.outer(e.vector, e.direction)
        n = self.ndof
        Minv = np.linalg.inv(self.M)
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ self.C]])
        return np.linalg.eigvals(A)
