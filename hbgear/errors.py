"""The package's errors and result status codes (the base layer: imports nothing from hbgear).

Errors
------
Every error hbgear raises for a failed computation derives from :class:`HbgearError`
(a ``RuntimeError``); bad input raises ``ValueError`` naming the argument.  An
``HbgearError`` carries ``status`` (one of the codes below, or None) and ``result``
(the failed result object, or None)::

    HbgearError
    +-- IntegrationError   a time integration failed (``code``: the integrator's own code)
    +-- ShootingError      a shooting solve (periodic_orbit, continue_orbit) failed
    +-- FRCError           a frequency-response computation failed
    +-- LyapunovError      a Lyapunov-exponent run failed

``hbgear.cli.common.CliError`` (bad command-line input) is both a ``ValueError`` and an
``HbgearError``.

The ``throw`` rule
------------------
Every public function with a ``throw`` argument defaults to ``throw=True`` and then
raises the subclass of :class:`HbgearError` named in its docstring, with the failed
result in ``err.result``, whenever that result would have ``success=False``.  With
``throw=False`` it returns the result instead, with ``success=False``, a negative
``status`` and a ``message`` saying what failed.  Input errors raise ``ValueError``
either way.

Status codes
------------
Every result object has ``success`` (bool), ``status`` (int) and ``message`` (str).
``status >= 0`` is success: :data:`SUCCESS` (0), or a positive code that qualifies it;
a negative code names the failure.  The codes are defined here once; modules re-export
the ones their results use under their historical names (e.g.
``hbgear.solve.CONVERGED is SUCCESS``).
"""

# ------------------------------------------------------------------ success (>= 0)
SUCCESS = 0              # converged / end of range reached / finished
STEP_CONVERGED = 1       # Newton step at the round-off floor (hbgear.solve)
LEFT_RANGE = 2           # a continuation left its parameter range through a fold
PERIOD_DIFFERS = 3       # a periodic orbit found, but its (minimal) period is not the requested one

# ------------------------------------------------------------------ failures (< 0)
MAX_ITER_REACHED = -1    # an iteration limit without convergence
NON_FINITE = -2          # a non-finite residual, Jacobian or state
SINGULAR_JACOBIAN = -3   # a Jacobian (or I - M) singular in double precision
LINE_SEARCH_FAILED = -4  # no decrease along a fresh Newton direction
INTEGRATION_FAILED = -5  # a time integration failed (IntegrationError)
NO_PERIOD = -6           # no period detected on the Poincare section
STEP_TOO_SMALL = -7      # the continuation step fell below ds_min
MAX_STEPS = -8           # a step or point limit reached before the end of the range
INITIAL_FAILED = -9      # the first point of a continuation did not converge
UNBOUNDED = -10          # the solution grew past the bound (the range is not covered)
INCOMPLETE = -11         # part of the requested result is missing (see the message)
NOT_CLASSIFIED = -12     # a statistical estimate too uncertain to classify

STATUS_NAMES = {
    SUCCESS: "success", STEP_CONVERGED: "step converged", LEFT_RANGE: "left the range",
    PERIOD_DIFFERS: "period differs from the requested one",
    MAX_ITER_REACHED: "not converged", NON_FINITE: "non-finite values",
    SINGULAR_JACOBIAN: "singular Jacobian", LINE_SEARCH_FAILED: "line search failed",
    INTEGRATION_FAILED: "integration failed", NO_PERIOD: "no period detected",
    STEP_TOO_SMALL: "step too small", MAX_STEPS: "step limit reached",
    INITIAL_FAILED: "initial point failed", UNBOUNDED: "unbounded",
    INCOMPLETE: "incomplete", NOT_CLASSIFIED: "not classified",
}


def status_name(status):
    """The name of a status code (``"status <n>"`` for an unknown one)."""
    return STATUS_NAMES.get(status, f"status {status}")


def is_success(status):
    """``status >= 0``."""
    return status >= 0


class HbgearError(RuntimeError):
    """Base of the errors hbgear raises for a failed computation.

    Attributes
    ----------
    status : int or None
        One of the status codes of :mod:`hbgear.errors`.
    result : object or None
        The failed result (with ``success=False``), when there is one.
    """

    def __init__(self, message="", result=None, status=None):
        super().__init__(message)
        self.result = result
        if status is None and result is not None:
            status = getattr(result, "status", None)
        self.status = status


class IntegrationError(HbgearError):
    """A time integration failed.  ``code`` is the integrator's own code (see
    :data:`hbgear.timedomain.integrate.STATUS_MESSAGES`), ``t`` the instant it stopped at,
    ``status`` is :data:`INTEGRATION_FAILED`."""

    def __init__(self, code, t, message=None):
        super().__init__(message or f"integration failed (code {code}) at tau = {t:.6g}",
                         status=INTEGRATION_FAILED)
        self.code = code
        self.t = t


class ShootingError(HbgearError):
    """A shooting solve that did not converge; ``result`` holds the failed
    :class:`~hbgear.shooting.orbit.OrbitResult` (or the failed branch)."""

    def __init__(self, message, result=None, status=None):
        super().__init__(message, result, status)


class FRCError(HbgearError):
    """A frequency-response computation that failed (raised unless ``throw=False``)."""


class LyapunovError(HbgearError):
    """A Lyapunov-exponent run that failed (raised unless ``throw=False``)."""


ERRORS = (HbgearError, IntegrationError, ShootingError, FRCError, LyapunovError)

__all__ = ["ERRORS", "FRCError", "HbgearError", "INCOMPLETE", "INITIAL_FAILED",
           "INTEGRATION_FAILED", "IntegrationError", "LEFT_RANGE", "LINE_SEARCH_FAILED",
           "LyapunovError", "MAX_ITER_REACHED", "MAX_STEPS", "NON_FINITE", "NOT_CLASSIFIED",
           "NO_PERIOD", "PERIOD_DIFFERS", "SINGULAR_JACOBIAN", "STATUS_NAMES", "STEP_CONVERGED", "STEP_TOO_SMALL",
           "SUCCESS", "ShootingError", "UNBOUNDED", "is_success", "status_name"]
