"""The element kinds: one table of the static characteristics ``g(u)``.

A nonlinear element of :class:`hbgear.model.system.System` produces the force
``m(tau) g(u)`` from the scalar ``u = w . q`` it reads.  Its characteristic ``g`` is
one of four kinds, each piecewise smooth on a few *regions* of ``u``:

========== ==== ======================================== ===============
kind       code ``g(u)``                                 regions
========== ==== ======================================== ===============
deadzone   0    ``u + b`` / ``0`` / ``u - b``  (backlash) -1, 0, +1
cubic      1    ``u**3``  (Duffing)                      0
linear     2    ``u``  (parametric stiffness, Mathieu)   0
unilateral 3    ``0`` / ``u - b``  (one-sided contact)   0, +1
========== ==== ======================================== ===============

``b > 0`` is the half-gap of the dead zone and the gap of the one-sided contact.
The dead zone is in region -1 for ``u < -b``, 0 for ``|u| <= b`` and +1 for
``u > b``; the one-sided contact in region 0 for ``u <= b`` and +1 for ``u > b``
(the boundaries belong to the open region 0, where ``g' = 0``).  Inside a region
``g`` is a polynomial, :func:`piece`; :func:`characteristic` is the piece of the
region ``u`` lies in.  The time integrator keeps each region *frozen* during a step
(the vector field inside the step is then smooth) and switches it at the located
boundary crossing, so it evaluates :func:`piece` with its own region.

Every engine reads this table: the numpy forms (:class:`ElementKind`, ``g``, ``dg``,
``region``, ``piece``, all vectorised) serve :class:`~hbgear.model.system.Element`,
the AFT residual and the metrics; the scalar forms (:func:`characteristic`,
:func:`piece`, :func:`region`) are plain Python functions of scalars that the
compiled kernels wrap with ``numba.njit(inline="always")`` where they compile
(:func:`hbgear.timedomain.backend.kernel`, :func:`hbgear.hb.aft.HBProblem`'s kernel).
They compare ``code`` against the module-level integers :data:`DEADZONE`,
:data:`CUBIC`, :data:`LINEAR` and :data:`UNILATERAL`, which numba freezes as
compile-time constants.  The module imports nothing but numpy.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

DEADZONE = 0       # backlash: g = u + b, 0, u - b on u < -b, |u| <= b, u > b
CUBIC = 1          # Duffing: g = u**3
LINEAR = 2         # parametric linear stiffness: g = u
UNILATERAL = 3     # one-sided contact: g = max(u - b, 0)

REGION_BELOW = -1  # dead zone: u < -b
REGION_OPEN = 0    # dead zone: |u| <= b; one-sided contact: u <= b; the smooth kinds' only region
REGION_ABOVE = 1   # u > b: contact on the positive side


# ---------------------------------------------------------------- scalar forms
def region(code, u, gap):
    """The region of ``u`` for an element of kind ``code`` with gap ``gap`` (scalars).

    Parameters
    ----------
    code : int
        One of :data:`DEADZONE`, :data:`CUBIC`, :data:`LINEAR`, :data:`UNILATERAL`.
    u : float
        The element's input ``w . q``.
    gap : float
        ``b > 0`` for the dead zone and the one-sided contact (read by them only).

    Returns
    -------
    int
        :data:`REGION_BELOW`, :data:`REGION_OPEN` or :data:`REGION_ABOVE`; always
        :data:`REGION_OPEN` for the cubic and the linear kinds.
    """
    if code == DEADZONE or code == UNILATERAL:
        if u > gap:
            return REGION_ABOVE
        if code == DEADZONE and u < -gap:
            return REGION_BELOW
    return REGION_OPEN


def piece(code, u, r, gap):
    """``g(u)`` and ``g'(u)`` on region ``r`` of an element of kind ``code`` (scalars).

    Valid for every ``u``: the polynomial of region ``r`` continued past its
    boundaries, which is what the integrator's frozen region evaluates.  For the
    cubic and the linear kinds ``r`` is ignored.

    Parameters
    ----------
    code : int
    u : float
    r : int
        The (frozen) region, one of the kind's regions.
    gap : float

    Returns
    -------
    g, dg : float
    """
    if code == DEADZONE or code == UNILATERAL:
        if r == REGION_ABOVE:
            return u - gap, 1.0
        if r == REGION_BELOW:
            return u + gap, 1.0
        return 0.0, 0.0
    if code == CUBIC:
        return u * u * u, 3.0 * u * u
    return u, 1.0


def characteristic(code, u, gap):
    """``g(u)`` and ``g'(u)`` of an element of kind ``code`` (scalars): the
    :func:`piece` of the :func:`region` that ``u`` lies in (``g' = 0`` on the
    boundaries ``u = +-b``, which belong to the open region).

    Written out rather than composed of :func:`region` and :func:`piece`: the kernels
    jit only the function they inline, and a plain Python function called from it
    would not compile, so the scalar forms call nothing (``tests/test_elements.py``
    checks the composition).

    Parameters
    ----------
    code : int
    u : float
    gap : float

    Returns
    -------
    g, dg : float
    """
    if code == DEADZONE or code == UNILATERAL:
        if u > gap:
            return u - gap, 1.0
        if code == DEADZONE and u < -gap:
            return u + gap, 1.0
        return 0.0, 0.0
    if code == CUBIC:
        return u * u * u, 3.0 * u * u
    return u, 1.0


# ---------------------------------------------------------------- numpy forms
def _region_gap(u, gap):
    return np.where(u > gap, REGION_ABOVE, np.where(u < -gap, REGION_BELOW, REGION_OPEN))


def _region_one_sided(u, gap):
    return np.where(u > gap, REGION_ABOVE, REGION_OPEN)


def _region_smooth(u, gap):
    return np.full(np.shape(u), REGION_OPEN)


def _g_deadzone(u, gap):
    return np.where(u > gap, u - gap, np.where(u < -gap, u + gap, 0.0))


def _dg_deadzone(u, gap):
    return (np.abs(u) > gap).astype(float)


def _g_unilateral(u, gap):
    return np.maximum(u - gap, 0.0)


def _dg_unilateral(u, gap):
    return (u > gap).astype(float)


def _g_cubic(u, gap):
    return u ** 3


def _dg_cubic(u, gap):
    return 3.0 * u ** 2


def _g_linear(u, gap):
    return u.copy()


def _dg_linear(u, gap):
    return np.ones_like(u)


@dataclass(frozen=True)
class ElementKind:
    """One kind of element: its code, name, regions and characteristic.

    Parameters
    ----------
    code : int
        The integer every engine (and every packed array) uses for the kind.
    name : str
        The name :class:`~hbgear.model.system.Element` takes.
    regions : tuple of int
        The regions of ``u``, increasing (see the module docstring).
    degree : int
        The degree of the polynomial ``g`` on each region.
    """

    code: int
    name: str
    regions: tuple
    degree: int
    _g: object = field(repr=False, compare=False)
    _dg: object = field(repr=False, compare=False)
    _region: object = field(repr=False, compare=False)

    @property
    def has_gap(self):
        """Whether the kind reads a gap ``b > 0`` (it then has several regions)."""
        return len(self.regions) > 1

    @property
    def piecewise_linear(self):
        """Whether ``g`` is linear on each region (the dynamics then is piecewise linear)."""
        return self.degree <= 1

    @property
    def one_sided(self):
        """Whether the contact acts on the positive side only (no region -1)."""
        return self.has_gap and REGION_BELOW not in self.regions

    def g(self, u, gap=0.0):
        """``g(u)``, vectorised (``gap`` a scalar or an array broadcast with ``u``)."""
        return self._g(np.asarray(u, dtype=float), np.asarray(gap, dtype=float))

    def dg(self, u, gap=0.0):
        """``g'(u)``, vectorised (0 on the boundaries ``u = +-b``)."""
        return self._dg(np.asarray(u, dtype=float), np.asarray(gap, dtype=float))

    def region(self, u, gap=0.0):
        """The region of each ``u`` (int array, vectorised)."""
        return self._region(np.asarray(u, dtype=float), np.asarray(gap, dtype=float)).astype(np.int64)

    def piece(self, u, r, gap=0.0):
        """``g`` and ``g'`` of region ``r`` (scalar or array, broadcast with ``u``)
        continued to every ``u``: the frozen-region form."""
        u = np.asarray(u, dtype=float)
        r = np.asarray(r)
        gap = np.asarray(gap, dtype=float)
        if not self.has_gap:
            return self.g(u, gap), self.dg(u, gap)
        g = np.where(r == REGION_ABOVE, u - gap, np.where(r == REGION_BELOW, u + gap, 0.0))
        return g, (r != REGION_OPEN).astype(float) * np.ones_like(u)


KINDS = {k.name: k for k in (
    ElementKind(DEADZONE, "deadzone", (REGION_BELOW, REGION_OPEN, REGION_ABOVE), 1,
                _g_deadzone, _dg_deadzone, _region_gap),
    ElementKind(CUBIC, "cubic", (REGION_OPEN,), 3, _g_cubic, _dg_cubic, _region_smooth),
    ElementKind(LINEAR, "linear", (REGION_OPEN,), 1, _g_linear, _dg_linear, _region_smooth),
    ElementKind(UNILATERAL, "unilateral", (REGION_OPEN, REGION_ABOVE), 1,
                _g_unilateral, _dg_unilateral, _region_one_sided),
)}
ELEMENT_KINDS = tuple(sorted(KINDS, key=lambda name: KINDS[name].code))   # names by code
BY_CODE = {k.code: k for k in KINDS.values()}


def kind(name):
    """The :class:`ElementKind` called ``name``; ValueError for an unknown kind."""
    try:
        return KINDS[name]
    except KeyError:
        raise ValueError(f"element kind must be one of {ELEMENT_KINDS}, got {name!r}") from None


def code(name):
    """The integer code of the kind called ``name``."""
    return kind(name).code


__all__ = ["BY_CODE", "CUBIC", "DEADZONE", "ELEMENT_KINDS", "KINDS", "LINEAR", "REGION_ABOVE",
           "REGION_BELOW", "REGION_OPEN", "UNILATERAL", "ElementKind", "characteristic", "code",
           "kind", "piece", "region"]
