"""Compiled condensed AFT residual (the optional numba path of :class:`hbgear.hb.aft.HBProblem`).

:func:`condensed` is the loop form of ``HBProblem._condensed``: the same per-harmonic
Schur complement, in the modal form of ``Z_LL^{-1}``, with the same real/complex layouts
(:mod:`hbgear.hb.linear`).  It is plain Python (and numpy) that numba compiles; the numpy
form stays the reference and the fallback, and a test checks that both agree to rounding.
The element characteristics are the scalar :func:`hbgear.model.elements.characteristic`
of the element table (its codes in ``group_kind``); the compiled path replaces
:data:`characteristic` here by its inlined jitted form.  The restriction to the modal
form and to the kinds of :data:`KIND_CODES` is the caller's to check.
"""
from __future__ import annotations

import numpy as np

from ..model import elements as _elements
from ..model.elements import characteristic   # replaced by its jitted form when compiled

KIND_CODES = {name: k.code for name, k in _elements.KINDS.items()}   # the table's codes


def condensed(xq, omega, nu, E, Einv, dft, idx1, idx2, weight, group_dir, group_kind,
              group_gap, group_of, mod, W, Vp, K, kC, k2M, lam, Pm, Qm, Fmean, powers, Fterms,
              perm, Xfull, R, J, dR):
    """Condensed residual, Jacobian and ``dR/dOmega``, written into ``Xfull`` (2H+1, n),
    ``R`` (size,), ``J`` (size, size) and ``dR`` (size,).

    Shapes: ``xq`` (2H+1, ns) the retained harmonics; ``E`` (N, 2H+1), ``Einv`` (2H+1, N);
    ``dft`` (2(2H+1), N), ``idx1``/``idx2`` (2H+1, 2H+1), ``weight`` (2H+1,) the Galerkin
    tables of :meth:`hbgear.hb.fourier.Fourier.galerkin`; ``group_dir`` (ns, g), ``group_kind``,
    ``group_gap`` (g,) the shared inputs and characteristics, ``group_of`` (e,); ``mod``
    (N, e); ``W`` (e, ns); ``Vp`` (e, n); ``K`` (n, n), ``kC``, ``k2M`` (H+1, n, n); the modal
    inverse ``lam`` (2l,), ``Pm`` (l, 2l), ``Qm`` (2l, l); the excitation ``Fmean`` (H+1, n)
    and ``Fterms`` (p, H+1, n) complex with ``Omega`` powers ``powers`` (p,); ``perm`` (n,)
    the permutation.  Everything indexed by DOF is in the permuted order (retained DOFs
    first), except ``Xfull``: its column ``perm[i]`` holds permuted DOF ``i``.
    """
    N = E.shape[0]
    ne = mod.shape[1]
    ng = group_dir.shape[1]
    # ---- samples of the nonlinear forces and their slopes
    U = E @ (xq @ group_dir)                                    # (N, g)
    gv = np.empty((N, ng))
    dgv = np.empty((N, ng))
    for j in range(ng):
        for i in range(N):
            gv[i, j], dgv[i, j] = characteristic(group_kind[j], U[i, j], group_gap[j])
    f = np.empty((N, ne))
    df = np.empty((N, ne))
    for e in range(ne):
        gj = group_of[e]
        for i in range(N):
            f[i, e] = mod[i, e] * gv[i, gj]
            df[i, e] = mod[i, e] * dgv[i, gj]
    fh = Einv @ f                                               # (2H+1, e)
    v = dft @ df                                                # (2 (2H+1), e)
    condensed_harmonics(xq, omega, nu, fh, v, idx1, idx2, weight, W, Vp, K, kC, k2M, lam, Pm,
                        Qm, Fmean, powers, Fterms, perm, Xfull, R, J, dR)


def condensed_harmonics(xq, omega, nu, fh, v, idx1, idx2, weight, W, Vp, K, kC, k2M, lam, Pm,
                        Qm, Fmean, powers, Fterms, perm, Xfull, R, J, dR):
    """The part of :func:`condensed` after the nonlinear forces: from their harmonics ``fh``
    (2H+1, e) and the Galerkin sums of their slopes ``v`` (2 (2H+1), e), sampled or exact
    (:mod:`hbgear.hb.exact`); the other arguments as there."""
    size2, ns = xq.shape
    H1 = (size2 + 1) // 2
    ne = fh.shape[1]
    n = K.shape[0]
    nl = n - ns
    w = omega / nu
    nv = v.shape[0]
    # ---- per harmonic (buffers allocated once)
    J[:, :] = 0.0
    m2 = lam.size
    xs = np.empty(ns, dtype=np.complex128)
    fc = np.empty(ne, dtype=np.complex128)
    Z = np.empty((n, n), dtype=np.complex128)
    F = np.empty(n, dtype=np.complex128)
    dF = np.empty(n, dtype=np.complex128)
    r0 = np.empty(n, dtype=np.complex128)
    d = np.empty(m2, dtype=np.complex128)
    ZP = np.empty((ns, m2), dtype=np.complex128)
    qr = np.empty(m2, dtype=np.complex128)
    inv_nu = 1.0 / nu
    G = np.empty((ns, nl), dtype=np.complex128)
    x = np.empty(n, dtype=np.complex128)
    Rk = np.empty(ns, dtype=np.complex128)
    schur = np.empty((ns, ns), dtype=np.complex128)
    Vt = np.empty((ns, ne), dtype=np.complex128)
    dfull = np.empty(n, dtype=np.complex128)
    dRk = np.empty(ns, dtype=np.complex128)
    w2 = w * w
    for k in range(H1):
        s = 1j * w * k
        c, sn = 2 * k - 1, 2 * k                                # real rows of harmonic k >= 1
        # complex harmonics of the retained DOFs and of the nonlinear forces
        if k == 0:
            for a in range(ns):
                xs[a] = xq[0, a]
            for e in range(ne):
                fc[e] = fh[0, e]
        else:
            for a in range(ns):
                xs[a] = xq[c, a] - 1j * xq[sn, a]
            for e in range(ne):
                fc[e] = fh[c, e] - 1j * fh[sn, e]
        for i in range(n):
            for j in range(n):
                Z[i, j] = K[i, j] - w2 * k2M[k, i, j] + (1j * w) * kC[k, i, j]
            F[i] = Fmean[k, i]
            dF[i] = 0.0
        for p in range(powers.size):
            pw = powers[p]
            op = omega ** pw
            dop = pw * omega ** (pw - 1) if pw else 0.0
            for i in range(n):
                F[i] += op * Fterms[p, k, i]
                dF[i] += dop * Fterms[p, k, i]
        # residual with x_L = 0
        for i in range(n):
            acc = -F[i]
            for a in range(ns):
                acc += Z[i, a] * xs[a]
            for e in range(ne):
                acc += Vp[e, i] * fc[e]
            r0[i] = acc
        # Z_LL^{-1} in modal form, G = Z_SL Z_LL^{-1}
        for m in range(m2):
            d[m] = 1.0 / (s - lam[m])
        # G = (Z_SL P) diag(d) Q and x_L = -P diag(d) (Q r_L), without forming Z_LL^{-1}
        for a in range(ns):
            for m in range(m2):
                acc = 0.0j
                for j in range(nl):
                    acc += Z[a, ns + j] * Pm[j, m]
                ZP[a, m] = acc * d[m]
            for i in range(nl):
                acc = 0.0j
                for m in range(m2):
                    acc += ZP[a, m] * Qm[m, i]
                G[a, i] = acc
        for m in range(m2):
            acc = 0.0j
            for j in range(nl):
                acc += Qm[m, j] * r0[ns + j]
            qr[m] = acc * d[m]
        for a in range(ns):
            x[a] = xs[a]
        for i in range(nl):
            acc = 0.0j
            for m in range(m2):
                acc -= Pm[i, m] * qr[m]
            x[ns + i] = acc
        for a in range(ns):
            acc = r0[a]
            for i in range(nl):
                acc -= G[a, i] * r0[ns + i]
            Rk[a] = acc
            for b in range(ns):
                acc = Z[a, b]
                for i in range(nl):
                    acc -= G[a, i] * Z[ns + i, b]
                schur[a, b] = acc
            for e in range(ne):
                acc = Vp[e, a] + 0.0j
                for i in range(nl):
                    acc -= G[a, i] * Vp[e, ns + i]
                Vt[a, e] = acc
        # d/dOmega at the recovered x_L
        for i in range(n):
            acc_c = 0.0j
            acc_m = 0.0j
            for j in range(n):
                acc_c += kC[k, i, j] * x[j]
                acc_m += k2M[k, i, j] * x[j]
            dfull[i] = (1j * acc_c - (2.0 * w) * acc_m) * inv_nu - dF[i]
        for a in range(ns):
            acc = dfull[a]
            for i in range(nl):
                acc -= G[a, i] * dfull[ns + i]
            dRk[a] = acc
        # real layout of R, dR, X and the block-diagonal linear part of J
        if k == 0:
            for a in range(ns):
                R[a] = Rk[a].real
                dR[a] = dRk[a].real
                for b in range(ns):
                    J[a, b] += schur[a, b].real
            for i in range(n):
                Xfull[0, perm[i]] = x[i].real
        else:
            for a in range(ns):
                R[c * ns + a] = Rk[a].real
                R[sn * ns + a] = -Rk[a].imag
                dR[c * ns + a] = dRk[a].real
                dR[sn * ns + a] = -dRk[a].imag
                for b in range(ns):
                    re, im = schur[a, b].real, schur[a, b].imag
                    J[c * ns + a, c * ns + b] += re
                    J[c * ns + a, sn * ns + b] += im
                    J[sn * ns + a, c * ns + b] -= im
                    J[sn * ns + a, sn * ns + b] += re
            for i in range(n):
                Xfull[c, perm[i]] = x[i].real
                Xfull[sn, perm[i]] = -x[i].imag
        # nonlinear part of J: the Galerkin rows of harmonic k, mixed by Vt
        for e in range(ne):
            for col in range(size2):
                if k == 0:
                    i1, i2 = idx1[0, col], idx2[0, col]
                    g_re = (v[i1, e] if i1 < nv else -v[i1 - nv, e]) + \
                        (v[i2, e] if i2 < nv else -v[i2 - nv, e])
                    gk = g_re * weight[0]
                else:
                    i1, i2 = idx1[c, col], idx2[c, col]
                    gc = (v[i1, e] if i1 < nv else -v[i1 - nv, e]) + \
                        (v[i2, e] if i2 < nv else -v[i2 - nv, e])
                    i1, i2 = idx1[sn, col], idx2[sn, col]
                    gs = (v[i1, e] if i1 < nv else -v[i1 - nv, e]) + \
                        (v[i2, e] if i2 < nv else -v[i2 - nv, e])
                    gk = (gc - 1j * gs) * weight[c]
                for a in range(ns):
                    t = Vt[a, e] * gk
                    for b in range(ns):
                        val = t * W[e, b]
                        if k == 0:
                            J[a, col * ns + b] += val.real
                        else:
                            J[c * ns + a, col * ns + b] += val.real
                            J[sn * ns + a, col * ns + b] -= val.imag
