"""Shared test configuration.

Hypothesis runs without a deadline (the machines are shared and noisy; speed
is measured in bench/, not in tests) and with a fixed derandomized profile so
that CI is reproducible.
"""

from __future__ import annotations

import os
import tempfile

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")
# The generated model code goes to a cache of the test run, not to the user's (tendon_model.scalar).
os.environ.setdefault(
    "CRAWLERGRIP_CACHE_DIR", os.path.join(tempfile.gettempdir(), f"crawlergrip-test-cache-{os.getuid()}")
)

settings.register_profile(
    "default",
    deadline=None,
    max_examples=60,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile(os.environ.get("CRAWLERGRIP_HYPOTHESIS_PROFILE", "default"))


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every pyplot figure a test opened (bare Figures are freed with their last reference)."""
    yield
    import sys

    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
