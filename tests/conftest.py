"""Shared test configuration: hypothesis profiles and small fixtures."""

from __future__ import annotations

import os

import pytest
from hypothesis import HealthCheck, settings

# CI profile: seeded (derandomized) and >= 2000 examples for the property tests that ask
# for it through settings(parent=...); "dev" is quicker for local iteration.
settings.register_profile("ci", derandomize=True, max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", derandomize=True, max_examples=200, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile(os.environ.get("SYMADAPT_HYPOTHESIS_PROFILE", "ci"))


@pytest.fixture
def example():
    """The Section 5 setup with seed 0."""
    import symadapt as sa

    return sa.paper_example(seed=0)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Compiled libraries go to one per-session temporary cache, not the user's."""
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))
