"""Defaults shared by several layers, defined once (the base layer: imports nothing from hbgear).

A default used by a low layer lives here so that every layer above imports the same value
instead of repeating the literal.
"""

PMAX = 32                # largest period looked for: the brute-force sweep, the shooting's period
                         # detection, CPNF branch switching and the plots' dense Poincare markers
TRANSIENT = 600          # periods integrated before detecting the period or estimating an
                         # exponent: the bearing modes (xi = 0.01) decay by e^{-0.01 tau},
                         # ~1e-11 after 600 T at Omega = 1.5
PERIOD_RTOL = 1e-6       # relative repetition tolerance of the Poincare section
SAMPLES_PER_PERIOD = 256  # dense samples of one period of a periodic orbit for its metrics
STABILITY_TOL = 1e-6     # |mu| <= 1 + tol counts as stable (absorbs round-off on the unit circle),
                         # for the monodromy (shooting) and Hill's multipliers alike

__all__ = ["PERIOD_RTOL", "PMAX", "SAMPLES_PER_PERIOD", "STABILITY_TOL", "TRANSIENT"]
