"""The defaults the library and the command line share, in a module that imports
nothing: the ``hbgear`` parser reads them without loading an engine.

The engines re-export them where they are used (:data:`hbgear.shooting.orbit.PMAX`,
:class:`hbgear.timedomain.SweepOptions`' fields, :func:`hbgear.frequency_response`'s
``harmonics``, ...), so a change here changes both.
"""

TRANSIENT = 600          # periods before the first point (brute-force sweep and shooting):
                         # the bearing modes (xi = 0.01) decay by e^{-0.01 tau}, ~1e-11 after
                         # 600 T at Omega = 1.5
TRANSIENT_NEXT = 300     # periods after a small change of Omega from a settled state: what is
                         # left of a unit disturbance is e^{-0.01 * 300 T}, ~3e-6 at Omega = 1.5
PMAX = 32                # largest period looked for: the brute-force sweep, the shooting's period
                         # detection, CPNF branch switching and the plots' dense Poincare markers
PERIOD_RTOL = 1e-6       # relative repetition tolerance of the Poincare section
SAMPLES_PER_PERIOD = 256  # dense samples of one period of a periodic orbit for its metrics
STABILITY_TOL = 1e-6     # |mu| <= 1 + tol counts as stable (absorbs round-off on the unit circle),
                         # for the monodromy (shooting) and Hill's multipliers alike

FRC_METHODS = ("df", "aft")   # describing function, or multi-harmonic AFT
FRC_HARMONICS = 15       # AFT harmonics of an FRC: the lam extremes of the gear presets
                         # converge to plotting accuracy at H = 15
FRC_SUBHARMONIC = 1      # nu: harmonics of Omega / nu
FRC_AFT = "auto"         # the AFT's nonlinear force: exact between the located contact crossings
                         # where every element is piecewise linear (no sampling wiggles, and as
                         # fast as the sampled AFT: BENCHMARKS.md, exact AFT), else sampled
FRC_AFT_CHOICES = ("auto", "exact", "sampled")

CPNF_METHODS = ("natural", "arclength")   # the predictor of the CPNF continuation

LOCUS_KINDS = ("fold", "pd", "ns", "grazing")   # the bifurcations a locus continues
LOCUS_METHODS = ("shooting", "hb")              # ... by shooting or by harmonic balance
LOCUS_EXTREMES = ("lam_min", "lam_max")         # a grazing locus follows one extreme of lam
LOCUS_BOUNDARIES = ("+b", "-b")                 # ... at one flank's boundary

MAP_METHODS = ("shooting", "harmonic_balance")   # I/P maps by CPNF shooting, n/I maps by HB
MAP_METHOD_ALIASES = {"cpnf": "shooting", "hb": "harmonic_balance"}   # the old names, kept
MAP_DIRECTIONS = ("up", "down", "both")   # the sweep direction of a map's rows
MAX_CELLS = 10_000_000   # larger maps need force=True: a guard against a typo in a grid
REPORT_ORBITS = 200      # orbits a map's explorer page precomputes besides the requested cells:
                         # ~2-10 ms each for the period-1 gear orbits, a few seconds in all
                         # (BENCHMARKS.md, the design-chart explorer)

__all__ = ["CPNF_METHODS", "FRC_AFT", "FRC_AFT_CHOICES", "FRC_HARMONICS", "FRC_METHODS", "FRC_SUBHARMONIC",
           "LOCUS_BOUNDARIES", "LOCUS_EXTREMES", "LOCUS_KINDS", "LOCUS_METHODS", "MAP_DIRECTIONS",
           "MAP_METHOD_ALIASES", "MAP_METHODS", "MAX_CELLS", "PERIOD_RTOL", "REPORT_ORBITS", "PMAX", "SAMPLES_PER_PERIOD",
           "STABILITY_TOL", "TRANSIENT", "TRANSIENT_NEXT"]
