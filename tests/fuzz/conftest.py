"""Hypothesis profiles of the fuzz suite.

The default suite runs every property on a few examples (profile ``default``: well under 30 s of CPU for the
whole folder).  The long fuzzing is the same properties on many examples: ``HYPOTHESIS_PROFILE=ci`` selects the
profile ``ci`` and marks every fuzz test ``full``, so ``.ci/run`` runs it with ``-m full``; ``-m full`` alone
selects the ``ci`` profile too.
"""

import os
import re

import pytest
from hypothesis import HealthCheck, settings

settings.register_profile("default", max_examples=12, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("ci", max_examples=300, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

HERE = os.path.dirname(os.path.abspath(__file__))


def _asks_for_full(config) -> bool:
    """Whether the -m expression selects the `full` marker (``-m full``, ``-m "full or slow"``)."""
    expr = config.getoption("markexpr", "") or ""
    return re.search(r"(?<!not )\bfull\b", expr) is not None


def _profile(config) -> str:
    return os.environ.get("HYPOTHESIS_PROFILE") or ("ci" if _asks_for_full(config) else "default")


def pytest_configure(config):  # runs when this conftest is loaded, before the fuzz modules are imported
    settings.load_profile(_profile(config))


@pytest.hookimpl(tryfirst=True)  # before pytest deselects by -m
def pytest_collection_modifyitems(config, items):
    if _profile(config) != "default":
        for item in items:
            if str(item.fspath).startswith(HERE):
                item.add_marker(pytest.mark.full)
