"""Lyapunov-weighted dynamics: walker populations that find elliptic islands
(alpha < 0) and the most chaotic regions (alpha > 0), with the large-deviation
estimator Lambda(alpha). See docs/lwd.md."""
from .backends import MemoryBackend, NpzBackend
from .driver import DEFAULT_EPS, DEFAULT_HISTORY, LWD
from .resample import Groups, Resampled, distinct_per_group, resample
from .state import Result, State

__all__ = ["LWD", "DEFAULT_EPS", "DEFAULT_HISTORY", "MemoryBackend", "NpzBackend", "Groups", "Resampled",
           "distinct_per_group", "resample", "Result", "State"]
