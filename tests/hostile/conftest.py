"""Fixtures of the hostile-input suite."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def verification():
    """One real verification of the bundled scenario without simulation (about 5 s), reused by
    the tests of the report writer."""
    from hostile.hostile_support import quick_verification

    return quick_verification()
