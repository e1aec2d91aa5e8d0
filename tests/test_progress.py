"""The progress bar says when numba compiles (a cache miss), and only then."""

import numba
import pytest

from swarmforage.progress import COMPILING, ProgressBar


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="nothing compiles")
def test_status_says_compiling_until_work_is_done():
    with ProgressBar("simulating", 2, status="0/1 trials", enabled=True) as bar:
        def status() -> str:
            return bar.progress.tasks[0].fields["status"]

        numba.njit(lambda x: x + 1)(1)  # a new function: numba compiles it
        assert status() == COMPILING
        bar.advance(1)
        assert status() == "0/1 trials"


def test_no_status_for_compiled_code_or_a_disabled_bar():
    add = numba.njit(lambda x: x + 2)
    add(1)
    with ProgressBar("simulating", 2, status="0/1 trials", enabled=True) as bar:
        add(2)  # already compiled: no event
        assert bar.progress.tasks[0].fields["status"] == "0/1 trials"
    with ProgressBar("simulating", 2, status="0/1 trials", enabled=False) as bar:
        numba.njit(lambda x: x + 3)(1)
        assert bar.progress.tasks[0].fields["status"] == "0/1 trials"
