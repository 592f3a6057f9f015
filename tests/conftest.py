"""Shared test setup: headless plotting, a private cache folder, deterministic hypothesis."""

from __future__ import annotations

import os
import tempfile

os.environ.setdefault("MPLBACKEND", "Agg")
# The symbolic derivation caches generated code; tests keep theirs out of the user's home.
os.environ.setdefault("PEINTRE_CACHE_DIR", tempfile.mkdtemp(prefix="peintre-test-cache-"))

from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile(
    "peintre",
    deadline=None,
    max_examples=40,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("peintre")
