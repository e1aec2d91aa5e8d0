"""In CI a missing part of the install fails instead of skipping (``conftest.skip_or_fail``)."""

from __future__ import annotations

import pytest

import conftest


@pytest.mark.parametrize("ci, outcome", [(False, pytest.skip.Exception),
                                         (True, pytest.fail.Exception)])
def test_skip_or_fail(monkeypatch, ci, outcome):
    monkeypatch.setattr(conftest, "IN_CI", ci)
    with pytest.raises(outcome, match="two threads"):
        conftest.skip_or_fail("needs two threads")
