"""Time-domain simulation: the switching DOP853 integrator and the brute-force sweep."""
from .._backend import get_backend, numba_available, set_backend
from .integrate import (Flow, IntegrationError, IntegratorOptions, Trajectory, integration_error,
                        simulate, static_state)

__all__ = ["Flow", "IntegrationError", "IntegratorOptions", "Trajectory", "get_backend",
           "integration_error", "numba_available", "set_backend", "simulate", "static_state"]
from .sweep import (PhasePortrait, SweepOptions, SweepPoint, SweepResult, detect_period,
                    orbit_metrics, orbit_samples_and_metrics, periodic_samples, phase_portrait,
                    sweep, unbounded)

__all__ += ["PhasePortrait", "SweepOptions", "SweepPoint", "SweepResult", "detect_period",
            "orbit_metrics", "orbit_samples_and_metrics", "periodic_samples", "phase_portrait", "sweep",
            "unbounded"]
