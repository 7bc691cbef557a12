"""Test-suite settings: no per-example deadlines (the 2-core machine is often shared,
and a slow example is not a failure); under CI the examples are derandomized, so a
landing never depends on the draw, while local runs keep exploring new examples."""

import os

from hypothesis import settings

settings.register_profile("local", deadline=None, print_blob=True)
settings.register_profile("ci", deadline=None, print_blob=True, derandomize=True)
settings.load_profile("ci" if os.environ.get("CI") else "local")


import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _private_cache_home(tmp_path_factory, monkeypatch):
    """No test writes the user's real cache folder (``skillweave run`` keeps its policy
    cache under $XDG_CACHE_HOME): each test gets a fresh one."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path_factory.mktemp("cache-home")))
