"""The study, bit for bit: every column of its result tables hashes as pinned.

A deliberate change of results re-pins with ``python -m tests.pin_study --write`` (see
``pin_study.py`` and docs/testing.md) in the same commit, which the review then sees.
"""

from __future__ import annotations

import pandas as pd
import pytest

from pin_study import load_pin, study_hashes, table_hashes


@pytest.mark.parametrize("name", sorted(load_pin()))
def test_study_results_are_bit_identical_to_the_pin(name):
    got, want = study_hashes(name), load_pin()[name]
    for table in ("trials", "counts"):
        columns = set(got[table]) | set(want[table])
        diff = {c for c in columns if got[table].get(c) != want[table].get(c)}
        assert not diff, (f"{name} {table}: columns changed {sorted(diff)}; if deliberate, "
                          "re-pin: python -m tests.pin_study --write " + name)


def test_the_hash_sees_values_dtype_and_rows_but_not_row_order():
    frame = pd.DataFrame({"scenario": ["a", "a", "b"], "round": [1, 1, 1], "trial": [1, 0, 0],
                          "collected": pd.Series([3, 2, 5], dtype="int16")})
    base = table_hashes(frame)
    assert table_hashes(frame.iloc[::-1]) == base
    changed = frame.copy()
    changed.loc[2, "collected"] = 4
    assert table_hashes(changed)["collected"] != base["collected"]
    assert table_hashes(changed)["trial"] == base["trial"]
    assert table_hashes(frame.astype({"collected": "int32"}))["collected"] != base["collected"]
    assert table_hashes(frame.iloc[:2])["rows"] != base["rows"]
