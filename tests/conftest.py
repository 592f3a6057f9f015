"""Shared test setup: headless plotting, a private cache folder, deterministic hypothesis."""

from __future__ import annotations

import os
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
# The symbolic derivation caches generated code; tests keep theirs out of the user's home.
os.environ.setdefault("PEINTRE_CACHE_DIR", tempfile.mkdtemp(prefix="peintre-test-cache-"))

import pytest  # noqa: E402
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "peintre",
    deadline=None,
    max_examples=40,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("peintre")


def pytest_configure(config) -> None:  # noqa: ANN001
    config.addinivalue_line(
        "markers", "allow_infeasible(*checks): run what the preflight checks would refuse (they only warn), "
        "to test the runtime guards on runs that fail on purpose")


@pytest.fixture(autouse=True)
def _allow_infeasible(request, monkeypatch):  # noqa: ANN001, ANN202
    marker = request.node.get_closest_marker("allow_infeasible")
    if marker is not None:
        monkeypatch.setenv("PEINTRE_ALLOW", ",".join(marker.args or ("reach", "joint-limits", "gains", "torque")))
    yield
