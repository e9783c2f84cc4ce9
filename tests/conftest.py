"""Shared pytest setup: deterministic hypothesis runs."""

from hypothesis import settings

settings.register_profile("vfdrake", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("vfdrake")
