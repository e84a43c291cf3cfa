"""The time integrator's data: a :class:`~hbgear.model.System` packed into the flat
arrays the DOP853 kernel reads, their parameter derivatives (for the sensitivity
equations), and the compiled kernel itself (loaded on first use).

Whether the kernel runs compiled is :func:`hbgear._backend.get_backend`'s choice.
"""
from __future__ import annotations

import numpy as np

from .._backend import jit_functions
from ..model import elements as _elements
from . import (_dop853, _dop853_coefficients, _kernel_dense, _kernel_events, _kernel_layout,
               _kernel_rhs, _kernel_sensitivity)

_STATE = {"kernel": None}
# The functions numba compiles in each kernel module (a module's callers are jitted after it)
RHS_FUNCTIONS = ("friction_layout", "friction_rhs", "friction_piece", "friction_omega_term",
                 "rhs")
SENSITIVITY_FUNCTIONS = ("_phase_sensitivity", "friction_sensitivity", "sensitivity_rhs")
DENSE_FUNCTIONS = ("dense_eval", "dense_dot", "_dense_comp", "hermite", "hermite_extremum_thetas")
EVENT_FUNCTIONS = ("_region_bounds", "initial_regions", "_first_exit", "illinois_update",
                   "_locate", "_extremum")
KERNEL_FUNCTIONS = ("full_rhs", "rk_step", "error_norm", "dense_coefficients",
                    "_friction_omega_jump", "integrate")
PROPAGATOR_FUNCTIONS = ("lagrange", "_interpolate", "dense_exit", "_flow_at", "solve_in_place",
                        "_affine", "_assemble", "dense_step", "propagate", "build")


def _kernel_modules():
    """The integrator's kernel modules in the order they are jitted (each calls only the
    ones before it): ``(module, functions, files its numba cache depends on besides its
    own)``, the files being those whose functions or constants it compiles in."""
    layout, coef, elements = (_kernel_layout.__file__, _dop853_coefficients.__file__,
                              _elements.__file__)
    return ((_kernel_rhs, RHS_FUNCTIONS, [layout, elements]),
            (_kernel_sensitivity, SENSITIVITY_FUNCTIONS, [_kernel_rhs.__file__, layout, elements]),
            (_kernel_dense, DENSE_FUNCTIONS, [coef]),
            (_kernel_events, EVENT_FUNCTIONS, [_kernel_dense.__file__, coef]),
            (_dop853, KERNEL_FUNCTIONS, kernel_sources()[1:]))


def _compile():
    # numba resolves globals at compile time, so the jitted versions must replace the
    # Python ones in the module namespace before the functions that call them compile:
    # the modules go in dependency order, and _dop853's re-exports of the other modules'
    # functions are rebound to the jitted ones
    import numba
    # the element table's scalar g, g' (a plain function of hbgear.model.elements), inlined
    # into every caller
    slope = numba.njit(inline="always", nogil=True)(_elements.piece)
    _kernel_rhs.element_slope = slope
    _kernel_sensitivity.element_slope = slope
    for module, names, sources in _kernel_modules():
        jit_functions(module, names, sources=sources)
        if module is not _dop853:
            for name in names:
                if name in vars(_dop853):
                    setattr(_dop853, name, getattr(module, name))
    from . import _propagator
    jit_functions(_propagator, PROPAGATOR_FUNCTIONS, sources=kernel_sources())
    return _dop853


def kernel_sources():
    """The files the integrator's compiled functions come from (:mod:`hbgear.timedomain._dop853`
    first, then the kernel modules it calls, the coefficients and the element table): a
    module whose kernels call them keys its numba cache on these too
    (:func:`hbgear._backend.jit_functions`)."""
    return [_dop853.__file__, _kernel_layout.__file__, _kernel_rhs.__file__,
            _kernel_sensitivity.__file__, _kernel_dense.__file__, _kernel_events.__file__,
            _dop853_coefficients.__file__, _elements.__file__]


def propagator():
    """The compiled grid-propagator module (:mod:`hbgear.timedomain._propagator`)."""
    module = _STATE.get("propagator")
    if module is None:
        kernel()
        from . import _propagator as module
        _STATE["propagator"] = module
    return module


def kernel():
    """The compiled kernel module (compiling it, or loading it from numba's cache, on
    first use)."""
    if _STATE["kernel"] is None:
        _STATE["kernel"] = _compile()
    return _STATE["kernel"]


def pack(system, omega):
    """The flat arrays the kernel reads, for ``system`` at frequency ``omega``.

    The first-order form is ``q'' = A [q; q'] + Minv F(t) - Minv N m(t) g(W q)``.

    Returns
    -------
    P : ndarray of float
        ``A``, ``Minv N``, ``W``, gaps, modulations, forcing, trig scratch, ``omega``.
    I : ndarray of int64
        Sizes, offsets into ``P``, element kinds and switch indices, harmonic
        orders, and the current region of every switching surface.
    sw_w : ndarray, shape (ns, n)
        One switching surface per distinct dead-zone direction and gap.
    sw_gap : ndarray, shape (ns,)
    """
    k = _dop853
    n = system.ndof
    Minv = np.linalg.inv(system.M)
    A = np.hstack([-Minv @ system.K, -Minv @ system.C])
    elements = system.elements
    ne = len(elements)
    lm = max([len(e.modulation.harmonics) for e in elements] + [1])
    W = np.zeros((ne, n))
    Bm = np.zeros((ne, n))
    kinds = np.zeros(ne, dtype=np.int64)
    esw = np.zeros(ne, dtype=np.int64)
    mmean = np.zeros(ne)
    mord = np.zeros((ne, lm), dtype=np.int64)
    mc = np.zeros((ne, lm))
    ms = np.zeros((ne, lm))
    switches = []
    # the kinds are the element table's codes; a kind with a gap (the dead zone, the one-sided
    # contact) is integrated on a switching surface with its region frozen.  The surfaces
    # carry no kind: a one-sided one (regions 0 and +1 only, the contact max(u - b, 0)) is
    # marked by a negative gap in sw_gap
    for i, e in enumerate(elements):
        W[i] = e.direction
        Bm[i] = Minv @ e.vector
        kinds[i] = e.code
        mmean[i] = e.modulation.mean
        for l, (order, amp, phase) in enumerate(e.modulation.harmonics):
            # amp cos(l w t + phase) = mc cos(l w t) + ms sin(l w t)
            mord[i, l], mc[i, l], ms[i, l] = order, amp * np.cos(phase), -amp * np.sin(phase)
        if e.table.has_gap:
            key = (tuple(e.direction), -e.gap if e.table.one_sided else e.gap)
            if key not in switches:
                switches.append(key)
            esw[i] = switches.index(key)
    ns = len(switches)
    sw_w = np.array([key[0] for key in switches], dtype=float).reshape(ns, n)
    sw_gap = np.array([key[1] for key in switches], dtype=float)   # < 0: one-sided
    mean, orders, fc, fs = system.excitation(omega)
    nf = orders.size
    L = int(max([1] + list(orders) + list(mord.ravel())))
    blocks = [A.ravel(), Bm.ravel(), W.ravel(), np.abs(sw_gap), mmean, mc.ravel(), ms.ravel(),
              Minv @ mean, (fc @ Minv.T).ravel(), (fs @ Minv.T).ravel(),
              np.zeros(2 * (L + 1)), np.array([float(omega)])]
    offsets = np.cumsum([0] + [b.size for b in blocks])[:-1]
    P = np.concatenate(blocks)
    fric_offset = 0
    if system.friction is not None and system.friction.mu != 0:
        fric_offset = P.size
        P = np.concatenate([P, _friction_block(system, Minv)])
    acc_offset = P.size
    P = np.concatenate([P, np.zeros(3 * ns)])
    # index of the coordinate an element reads when its direction is a unit vector, else -1
    unit = np.array([int(np.flatnonzero(w)[0]) if (np.count_nonzero(w) == 1 and w[np.flatnonzero(w)[0]] == 1.0)
                     else -1 for w in W], dtype=np.int64)
    ints = [kinds, esw, mord.ravel(), orders.astype(np.int64), np.zeros(ns, dtype=np.int64), unit]
    header = np.zeros(k.I_HEADER, dtype=np.int64)
    header[[k.I_N, k.I_NE, k.I_NS, k.I_L, k.I_NF, k.I_LM]] = n, ne, ns, L, nf, lm
    header[k.I_OA:k.I_OMEGA + 1] = offsets
    int_offsets = k.I_HEADER + np.cumsum([0] + [b.size for b in ints])[:-1]
    header[k.I_KINDS:k.I_UNIT + 1] = int_offsets
    header[k.I_FRIC] = fric_offset
    header[k.I_OACC] = acc_offset
    I = np.concatenate([header] + ints).astype(np.int64)
    return P, I, np.ascontiguousarray(sw_w), sw_gap


def _friction_block(system, Minv):
    """The friction block of ``P`` (layout in :mod:`hbgear.timedomain._kernel_layout`,
    ``I_FRIC``)."""
    fr = system.friction
    mask = np.zeros(len(system.elements))
    mask[list(fr.elements)] = 1.0
    pieces = np.column_stack([fr.phases, fr.signs, fr.arms, fr.slopes]).ravel()
    scratch = np.zeros(_dop853.FR_SCRATCH + 2 * len(system.elements))
    return np.concatenate([[float(len(fr.phases)), 0.0], fr.damping,
                           fr.mu * (Minv @ fr.vector_a), fr.mu * (Minv @ fr.vector_b),
                           mask, pieces, scratch])


def has_friction(I):
    """Whether the packed system carries a friction block."""
    return int(I[_dop853.I_FRIC]) > 0


SENS_FD_STEP = 1e-4   # relative step of the central difference of the packed arrays in a
                      # parameter: exact (to rounding, ~1e-12) for the parameters that enter
                      # the arrays linearly, O(h^2) ~ 1e-8 relative otherwise


FRICTION_PHASE_TOL = 1e-12   # a friction switching phase that moves by more than this with a
                             # parameter moves the switching instants: no sensitivity


def _data_size(P, I):
    """Length of the part of ``P`` a sensitivity differentiates: the data blocks
    ``A .. fs`` (they precede the scratch), and with friction everything up to the
    end of the friction's pieces (the trig scratch and ``omega`` in between get zero
    derivatives; the friction's scratch is left out)."""
    k = _dop853
    o = int(I[k.I_FRIC])
    if o == 0:
        return int(I[k.I_OWORK])
    return o + 2 + 3 * int(I[k.I_N]) + int(I[k.I_NE]) + 4 * int(P[o])


def _friction_phases(P, I):
    """The friction's switching phases in a packed system (a view), or None."""
    o = int(I[_dop853.I_FRIC])
    if o == 0:
        return None
    opc = o + 2 + 3 * int(I[_dop853.I_N]) + int(I[_dop853.I_NE])
    return P[opc:opc + 4 * int(P[o]):4]


def omega_derivative(system, omega, P, I):
    """``dP/dOmega`` of the data blocks: only the forcing amplitudes ``Omega^k`` depend
    on ``Omega`` (the phases are handled by the kernel's ``I_DOMEGA`` terms).

    Returns
    -------
    ndarray, shape (_data_size(P, I),)
        Zero outside the forcing (the friction data do not depend on ``Omega``).
    """
    k = _dop853
    n = system.ndof
    Minv = np.linalg.inv(system.M)
    dP = np.zeros(_data_size(P, I))
    ofc, ofs = int(I[k.I_OFC]), int(I[k.I_OFS])
    for i, h in enumerate(system.harmonics):
        p = h.omega_power
        scale = p * omega ** (p - 1) if p else 0.0
        dP[ofc + i * n:ofc + (i + 1) * n] = scale * (Minv @ h.cos)
        dP[ofs + i * n:ofs + (i + 1) * n] = scale * (Minv @ h.sin)
    return dP


def parameter_derivative(system, omega, name, P, I, rel_step=SENS_FD_STEP):
    """``dP/dp`` of the data blocks for the parameter ``name`` of ``system.params``.

    The system is rebuilt at ``p -+ h`` (``system.replace``) and packed; the
    derivative is the central difference of the packed arrays, or a one-sided
    difference when one side is not a valid parameter set.  The arrays are
    linear in most parameters (damping, stiffness ratios, loads, ``alpha``,
    ``b``, ``delta``, ``eps``, ``mu``), for which the difference is exact up to
    rounding; the kernel then forms ``dF/dp`` analytically from them
    (:func:`hbgear.timedomain._kernel_sensitivity.sensitivity_rhs`).  With friction the
    friction's data (``d``, ``mu M^-1 v_A``, ``mu M^-1 v_B`` and the pieces'
    ``A``, ``beta``, slopes) are differentiated too, but not its switching
    phases: those must not move with ``p``.

    Raises
    ------
    ValueError
        When ``name`` is not a real parameter, or the model's structure (number
        of elements, harmonics or switching surfaces) changes with it, or it
        moves the friction's switching phases (tooth numbers, pressure or shaft
        angle: the switching instants would move with ``p``).
    """
    params = system.params
    if params is None or not hasattr(params, name):
        raise ValueError(f"parameter {name!r} is not a field of the model's parameters")
    p = getattr(params, name)
    if isinstance(p, bool) or not isinstance(p, (int, float)):
        raise ValueError(f"parameter {name!r} must be a real number, got {p!r}")
    # relative to |p|: the dimensional bevel fields are far from 1 (module 4e-3 m, a bearing
    # clearance of 1e-4 m, which an absolute step of 1e-4 would close)
    h = rel_step * (abs(float(p)) if p != 0 else 1.0)
    size = _data_size(P, I)
    phases = _friction_phases(P, I)
    side = {}
    for sign in (1.0, -1.0):
        try:
            other = system.replace(**{name: float(p) + sign * h})
        except ValueError:
            continue
        P2, I2, _, _ = pack(other, omega)
        if phases is not None:
            ph2 = _friction_phases(P2, I2)
            if ph2 is None or ph2.shape != phases.shape or np.max(
                    np.abs(ph2 - phases)) > FRICTION_PHASE_TOL:
                raise ValueError(
                    f"the friction's switching phases change with {name} near {p!r} (tooth "
                    f"numbers, pressure or shaft angle set them): the switching instants would "
                    f"move with {name}, a structural change: no sensitivity to {name!r}")
        if P2.shape != P.shape or I2.shape != I.shape or not np.array_equal(
                np.delete(I2, _region_slots(I2)), np.delete(I, _region_slots(I))):
            raise ValueError(f"the model's structure changes with {name} near {p!r} "
                             f"(an element or a harmonic appears or vanishes): no sensitivity")
        side[sign] = P2[:size]
    base = P[:size]
    if 1.0 in side and -1.0 in side:
        dP = (side[1.0] - side[-1.0]) / (2 * h)
    elif 1.0 in side:
        dP = (side[1.0] - base) / h
    elif -1.0 in side:
        dP = (base - side[-1.0]) / h
    else:
        raise ValueError(f"no valid parameter set near {name} = {p!r} for the sensitivity")
    # the scratch between the data blocks and the friction block, and the phases (held
    # fixed above: their difference is rounding), have no derivative
    dP[int(I[_dop853.I_OWORK]):int(I[_dop853.I_OMEGA]) + 1] = 0.0
    if phases is not None:
        o = int(I[_dop853.I_FRIC])
        opc = o + 2 + 3 * int(I[_dop853.I_N]) + int(I[_dop853.I_NE])
        dP[o] = 0.0
        dP[opc:size:4] = 0.0
    return dP


def _region_slots(I):
    """Indices of the region slots in ``I`` (they change while integrating)."""
    k = _dop853
    o = int(I[k.I_REG])
    return np.arange(o, o + int(I[k.I_NS]))


def with_sensitivity(P, I, dP, column, omega_phase):
    """Packed arrays whose tangent ``column`` carries the sensitivity to a parameter.

    Parameters
    ----------
    P, I : ndarray
        From :func:`pack`.
    dP : ndarray, shape (_data_size(P, I),)
        Derivatives of the data blocks, laid out as in ``P`` (:func:`omega_derivative`,
        :func:`parameter_derivative`).
    column : int
        Tangent column (0-based) that receives ``dF/dp``.
    omega_phase : bool
        True for ``p = Omega``: add the derivative of the phases ``l Omega t``.

    Returns
    -------
    P2, I2 : ndarray
    """
    k = _dop853
    dP = np.asarray(dP, dtype=float)
    size = _data_size(P, I)
    if dP.shape != (size,):
        raise ValueError(f"dP must have shape ({size},), got {dP.shape}")
    if int(column) != column or column < 0:
        raise ValueError(f"column must be an integer >= 0, got {column!r}")
    P2 = np.concatenate([P, dP])
    I2 = I.copy()
    I2[k.I_SENS] = int(column) + 1
    I2[k.I_ODP] = P.size
    I2[k.I_DOMEGA] = 1 if omega_phase else 0

    def zero(*blocks):
        return all(not np.any(dP[int(I[j]):int(I[j]) + size]) for j, size in blocks)

    n, ne, ns, lm = (int(I[j]) for j in (k.I_N, k.I_NE, k.I_NS, k.I_LM))
    skip = 0
    if zero((k.I_OA, 2 * n * n), (k.I_OFMEAN, n)):
        skip |= k.DSKIP_LINEAR
    if zero((k.I_OB, ne * n), (k.I_OW, ne * n), (k.I_OGAP, ns), (k.I_OMMEAN, ne),
            (k.I_OMC, ne * lm), (k.I_OMS, ne * lm)):
        skip |= k.DSKIP_ELEMENTS
    I2[k.I_DSKIP] = skip
    return P2, I2


def unpack_derivative(d):
    """The derivative blocks ``dA, dBm, dW, dgaps, dmmean, dmc, dms, dfmean, dfc, dfs``
    of an unpacked system with a sensitivity (views into ``d["dP"]``), same shapes;
    with friction also ``friction``: the derivatives of its ``d``, ``va``, ``vb``,
    ``signs``, ``arms`` and ``slopes``."""
    dP = d["dP"]
    out, o = {}, 0
    for name in ("A", "Bm", "W", "gaps", "mmean", "mc", "ms", "fmean", "fc", "fs"):
        a = d[name]
        out[name] = dP[o:o + a.size].reshape(a.shape)
        o += a.size
    out["friction"] = None
    if d.get("friction") is not None:
        n, ne = d["n"], d["kinds"].size
        od = d["fric_offset"] + 2
        pieces = dP[od + 3 * n + ne:].reshape(-1, 4)
        out["friction"] = dict(d=dP[od:od + n], va=dP[od + n:od + 2 * n],
                               vb=dP[od + 2 * n:od + 3 * n], signs=pieces[:, 1],
                               arms=pieces[:, 2], slopes=pieces[:, 3])
    return out


def regions_view(I):
    """The current dead-zone regions of a packed system: a view into ``I``."""
    o = int(I[_dop853.I_REG])
    return I[o:o + int(I[_dop853.I_NS])]


def unpack(P, I):
    """The named arrays of a packed system (for the scipy path and for tests)."""
    k = _dop853
    n, ne, ns, L, nf, lm = (int(I[j]) for j in (k.I_N, k.I_NE, k.I_NS, k.I_L, k.I_NF, k.I_LM))

    def block(j, size, shape):
        o = int(I[j])
        return P[o:o + size].reshape(shape)

    def iblock(j, size, shape):
        o = int(I[j])
        return I[o:o + size].reshape(shape)

    return dict(
        A=block(k.I_OA, 2 * n * n, (n, 2 * n)), Bm=block(k.I_OB, ne * n, (ne, n)),
        W=block(k.I_OW, ne * n, (ne, n)), gaps=block(k.I_OGAP, ns, (ns,)),
        mmean=block(k.I_OMMEAN, ne, (ne,)), mc=block(k.I_OMC, ne * lm, (ne, lm)),
        ms=block(k.I_OMS, ne * lm, (ne, lm)), fmean=block(k.I_OFMEAN, n, (n,)),
        fc=block(k.I_OFC, nf * n, (nf, n)), fs=block(k.I_OFS, nf * n, (nf, n)),
        omega=float(P[int(I[k.I_OMEGA])]), kinds=iblock(k.I_KINDS, ne, (ne,)),
        esw=iblock(k.I_ESW, ne, (ne,)), mord=iblock(k.I_MORD, ne * lm, (ne, lm)),
        ford=iblock(k.I_FORD, nf, (nf,)), reg=iblock(k.I_REG, ns, (ns,)), n=n,
        acc=block(k.I_OACC, 3 * ns, (ns, 3)),
        sens_col=int(I[k.I_SENS]) - 1, domega=bool(I[k.I_DOMEGA]),
        friction=_unpack_friction(P, I, n, ne), fric_offset=int(I[k.I_FRIC]),
        dP=P[int(I[k.I_ODP]):int(I[k.I_ODP]) + _data_size(P, I)] if int(I[k.I_SENS]) else None)


def _unpack_friction(P, I, n, ne):
    """The friction block as named arrays (views), or None."""
    o = int(I[_dop853.I_FRIC])
    if o == 0:
        return None
    npc = int(P[o])
    od = o + 2
    pieces = P[od + 3 * n + ne:od + 3 * n + ne + 4 * npc].reshape(npc, 4)
    return dict(d=P[od:od + n], va=P[od + n:od + 2 * n], vb=P[od + 2 * n:od + 3 * n],
                mask=P[od + 3 * n:od + 3 * n + ne] != 0.0, phases=pieces[:, 0], signs=pieces[:, 1],
                arms=pieces[:, 2], slopes=pieces[:, 3])
