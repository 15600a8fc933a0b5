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


@pytest.fixture(scope="session")
def sinrat_guard():
    """``controller-11`` proved on the basis of examples/model_sinrat.toml for its law
    (``proofs_checks.controller_result``): one z3 proof shared by the tests that read it."""
    from pathlib import Path

    import proofs_checks as pc
    import symadapt as sa

    model = sa.load_model(Path(__file__).resolve().parent.parent / "examples" / "model_sinrat.toml")
    return pc.controller_result(model.plant.basis, model.law)


@pytest.fixture(autouse=True)
def _private_cache(tmp_path_factory, monkeypatch):
    """Compiled libraries go to one per-session temporary cache, not the user's."""
    monkeypatch.setenv("SYMADAPT_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "cache"))


# -- the documentation site: built in a background process while the other tests run ------
def _site_command(out):
    import sys

    docs = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "docs")
    return [sys.executable, "-m", "sphinx", "-b", "html", "-W", "--keep-going", "-q", docs, str(out)]


def pytest_collection_finish(session):
    """Start the site build (tests/test_docs.py's ``site``) as soon as a test that needs it is
    collected, so its minute of work overlaps the rest of the suite on the second core."""
    import importlib.util
    import subprocess
    import tempfile

    if hasattr(session.config, "workerinput"):
        # a pytest-xdist worker: every worker collects every test, so none can tell whether the
        # site's tests are its own; the worker that runs them builds the site (the other workers
        # keep the other cores busy meanwhile)
        return
    if not any("site" in getattr(item, "fixturenames", ()) for item in session.items):
        return
    if importlib.util.find_spec("sphinx") is None or importlib.util.find_spec("myst_nb") is None:
        return
    root = tempfile.mkdtemp(prefix="symadapt-site-")
    env = dict(os.environ, SYMADAPT_CACHE_DIR=os.path.join(root, "cache"))
    log = open(os.path.join(root, "build.log"), "w+")
    proc = subprocess.Popen(_site_command(os.path.join(root, "html")), stdout=log, stderr=subprocess.STDOUT,
                            env=env, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    session.config._symadapt_site = (proc, root, log)


def pytest_sessionfinish(session):
    import shutil

    started = getattr(session.config, "_symadapt_site", None)
    if started is not None:
        proc, root, log = started
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        log.close()
        shutil.rmtree(root, ignore_errors=True)
