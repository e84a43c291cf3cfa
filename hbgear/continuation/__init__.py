"""Pseudo-arclength continuation of :math:`R(x, p) = 0`, :math:`x \\in \\mathbb{R}^n`.

Generic: the residual is any smooth map returning its Jacobians (Allgower & Georg 1990, "Numerical
Continuation Methods", chapters 2 and 6; Seydel 2010, "Practical Bifurcation
and Stability Analysis", section 4.6). The unknowns are scaled,
:math:`x = S x_s` with :math:`S = \\mathrm{diag}(\\text{scale})`, and a branch
point is :math:`y = (x_s, p) \\in \\mathbb{R}^{n+1}`.

From a point :math:`y_k` with unit tangent :math:`t_k` (the null vector of
:math:`[R_x S, R_p]`, of shape (n, n+1), oriented by :math:`t_k \\cdot t_{k-1} > 0`),
one step predicts :math:`\\hat y = y_k + \\Delta s\\, t_k` and corrects by
Newton's method on the bordered system, orthogonally to the tangent:

.. math::

    \\begin{bmatrix} R(S x_s, p) \\\\ t_k \\cdot (y - \\hat y) \\end{bmatrix} = 0,
    \\qquad J = \\begin{bmatrix} R_x S & R_p \\\\ t_k^T \\end{bmatrix}.

The next tangent solves :math:`J z = e_{n+1}`, :math:`t_{k+1} = z/\\|z\\|`. The
step adapts to the corrector's iteration count :math:`N_k` (Seydel 4.6.1):

.. math::

    \\Delta s_{k+1} = \\mathrm{clip}\\Big(\\Delta s_k\\,
    \\mathrm{clip}\\big(\\sqrt{N^*/\\max(N_k, 1)},\\ \\text{shrink},\\ \\text{grow}\\big),
    \\ \\Delta s_{\\min},\\ \\Delta s_{\\max}\\Big) \\cdot h(x, p),

with :math:`N^*` = ``target_iter`` and :math:`h` the optional ``step_hook``.
A failed corrector multiplies the step by ``shrink`` and retries, and so does a step
whose tangent turns by more than 53 degrees (angle control, :data:`MIN_TURN_COS`):
a larger turn in one step can leave the new tangent oriented back along the branch,
which then retraces itself.

A fold is a sign change of :math:`dp/ds = t_{n+1}` between consecutive points.
It is located by the Illinois method on :math:`\\sigma \\mapsto t_{n+1}(\\sigma)`,
where the point at :math:`\\sigma \\in (0, t_k \\cdot (y_{k+1} - y_k))` is
corrected from :math:`y_k + \\sigma t_k` as in a step.
"""
from .driver import continuation
from .folds import point_between
from .options import (END_OF_RANGE, INITIAL_FAILED, LEFT_RANGE, MAX_STEPS, STEP_TOO_SMALL,
                      STOP_END_OF_RANGE, STOP_INITIAL_FAILED, STOP_LEFT_RANGE, STOP_MAX_STEPS,
                      STOP_REASONS, STOP_STEP_TOO_SMALL, STOP_UNBOUNDED, UNBOUNDED,
                      ContinuationOptions)
from .corrector import fixed_parameter_solve
from .records import Branch, SpecialPoint

__all__ = ["Branch", "ContinuationOptions", "END_OF_RANGE", "INITIAL_FAILED", "LEFT_RANGE",
           "MAX_STEPS", "STEP_TOO_SMALL", "STOP_END_OF_RANGE", "STOP_INITIAL_FAILED",
           "STOP_LEFT_RANGE", "STOP_MAX_STEPS", "STOP_REASONS", "STOP_STEP_TOO_SMALL",
           "STOP_UNBOUNDED", "SpecialPoint", "UNBOUNDED", "continuation",
           "fixed_parameter_solve", "point_between"]
