"""Shared set-up for the pure-Python core tests: no Blender, deterministic hypothesis runs."""
import os
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
for path in (REPO_ROOT, os.path.join(REPO_ROOT, "tests")):  # tests/: shared test meshes
    if path not in sys.path:
        sys.path.insert(0, path)

settings.register_profile(
    "core",
    derandomize=True,
    max_examples=60,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
    print_blob=True,
)
# HYPOTHESIS_PROFILE=thorough: many random examples, for hunting edge cases by hand (not in CI).
settings.register_profile("thorough", max_examples=5000, deadline=None, database=None,
                          suppress_health_check=[HealthCheck.too_slow], print_blob=True)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "core"))


@pytest.fixture
def rng():
    return np.random.default_rng(20020707)
