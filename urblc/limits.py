"""Limits shared by the overlay's schema and the run-time checks.

No imports here, so that both the pydantic path (an overlay) and the artifact path (a run
from a build) can check against the same numbers.
"""

MIN_PERIOD = 1e-6  # [s] the shortest step, control or output period
MAX_PERIOD = 1e4  # [s] the longest (2.8 h)
