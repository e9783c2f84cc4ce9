"""Shared pytest setup: deterministic hypothesis runs."""

import pytest
from hypothesis import settings

settings.register_profile("vfdrake", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("vfdrake")


@pytest.fixture
def compensation_registry():
    """The process's compensation registry, restored after the test (nothing leaks)."""
    import vfdrake

    with vfdrake.compensations().scoped() as registry:
        yield registry
