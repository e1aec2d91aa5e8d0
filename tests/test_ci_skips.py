"""In CI a missing compiled path fails instead of skipping (``conftest.skip_or_fail``)."""

from __future__ import annotations

import pytest

import conftest


@pytest.mark.parametrize("ci, numpy_only, outcome", [
    (False, False, pytest.skip.Exception), (True, False, pytest.fail.Exception),
    (True, True, pytest.skip.Exception)])
def test_skip_or_fail(monkeypatch, ci, numpy_only, outcome):
    monkeypatch.setattr(conftest, "IN_CI", ci)
    monkeypatch.setattr(conftest, "NUMPY_ONLY", numpy_only)
    with pytest.raises(outcome, match="two threads"):
        conftest.skip_or_fail("needs two threads")


def test_numba_expected_fails_in_ci_without_numba(monkeypatch):
    monkeypatch.setattr(conftest.importlib.util, "find_spec", lambda name: None)
    monkeypatch.setattr(conftest, "IN_CI", False)
    assert conftest.numba_expected() is False
    monkeypatch.setattr(conftest, "IN_CI", True)
    monkeypatch.setattr(conftest, "NUMPY_ONLY", False)
    with pytest.raises(pytest.fail.Exception, match="numba is not installed in CI"):
        conftest.numba_expected()
