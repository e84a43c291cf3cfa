"""The packed system's layout: the element kinds and the offsets the kernels read.

:func:`hbgear.timedomain.backend.pack` lays a :class:`~hbgear.model.System` out in one
float array ``P`` and one int array ``I``; the header of ``I`` (``I_HEADER`` slots)
holds the sizes and the offsets below.  Plain integers, which numba freezes as
compile-time constants in every kernel module that imports them (the right-hand side
:mod:`hbgear.timedomain._kernel_rhs`, the sensitivity
:mod:`hbgear.timedomain._kernel_sensitivity`, the integrator
:mod:`hbgear.timedomain._dop853`); this module holds no function.
"""
from ..model import elements as _elements

# The element kinds: the codes of the element table (:mod:`hbgear.model.elements`),
# frozen by numba as compile-time constants.  A dead zone and a one-sided contact are
# both integrated on a switching surface (``I[I_ESW]``), with their frozen region.
KIND_DEADZONE = _elements.DEADZONE
KIND_CUBIC = _elements.CUBIC
KIND_LINEAR = _elements.LINEAR
KIND_UNILATERAL = _elements.UNILATERAL


# Layout of the packed system: one float array ``P`` and one int array ``I``
# (two arguments instead of fifteen: numba reference-counts every array it
# unpacks from a tuple, which cost more than the arithmetic of a call).
I_N, I_NE, I_NS, I_L, I_NF, I_LM = 0, 1, 2, 3, 4, 5
I_OA, I_OB, I_OW, I_OGAP, I_OMMEAN, I_OMC, I_OMS, I_OFMEAN, I_OFC, I_OFS, I_OWORK, I_OMEGA = range(6, 18)
I_KINDS, I_ESW, I_MORD, I_FORD, I_REG, I_UNIT = range(18, 24)
# Parameter sensitivity (optional, see
# :func:`hbgear.timedomain._kernel_sensitivity.sensitivity_rhs`): ``I[I_SENS]`` is
# one plus the tangent column that carries ``s = dx/dp`` (0: none), ``I[I_ODP]``
# the offset in ``P`` of the derivatives ``dP/dp`` of the data blocks (``A`` to
# ``fs``, laid out as in ``P``), ``I[I_DOMEGA]`` is 1 when ``p = Omega`` (the
# phases ``l Omega t`` then contribute ``l t`` times the quadrature terms).
I_SENS, I_ODP, I_DOMEGA = 24, 25, 26
# Friction: ``I[I_FRIC]`` is the offset in ``P`` of the friction block (0: none), laid out as
# [npieces, 0 (reserved), d (n), v_A (n), v_B (n), element mask (ne), pieces (4 per piece: phase, A,
# beta, d beta / d phase), piece scratch (FR_SCRATCH), per-element m g and m g' (2 ne)].
# Its data (up to the piece scratch) are part of what a parameter sensitivity differentiates:
# with friction, ``dP`` runs up to the end of the pieces (``I_OWORK`` and ``omega``: zeros).
I_FRIC = 27
# Region times: ``I[I_OACC]`` is the offset in ``P`` of ``3 ns`` accumulators, the time spent
# in regions -1, 0, +1 of every switching surface (``P[o + 3 s + r + 1]``), summed over the
# accepted steps (cut at the located switching instants): exact duty coefficients for the
# duty metrics NMDC and BMDC (:meth:`hbgear.timedomain.Flow.region_times`).
I_OACC = 28
# Zero blocks of a sensitivity's ``dP`` (bits of ``I[I_DSKIP]``, set by
# :func:`hbgear.timedomain.backend.with_sensitivity`): ``DSKIP_LINEAR``, ``dA`` and the
# mean force's derivative vanish; ``DSKIP_ELEMENTS``, the elements' data (``B``, ``W``,
# gaps, modulations) do.  ``F_p`` then skips their terms: for ``Omega`` only the forcing
# and the phases remain.
I_DSKIP = 29
DSKIP_LINEAR, DSKIP_ELEMENTS = 1, 2
I_HEADER = 30
FR_SCRATCH = 6        # current piece: A, beta at its start, d beta / dt, its start, its end, its index
