"""A Ctrl-C that arrives inside compiled code stops the run as interrupted, never as a stage's failure.

numba's dispatcher, interrupted, returns with the KeyboardInterrupt set, and Python raises
``SystemError: ... returned a result with an exception set`` caused by it. Seen once in 30 runs
stopped at random moments (``tests/bench/bench_faults.py``): the run ended with exit status 2,
"dtw=numba failed in path", instead of 130.
"""

from __future__ import annotations

import pytest

import lfd
from lfd.errors import StageError
from lfd.steps import step


def _interrupted_in_compiled_code(dtw):
    try:
        raise KeyboardInterrupt
    except KeyboardInterrupt as interrupt:
        raise SystemError(
            "CPUDispatcher(<function path_squared>) returned a result with an exception set"
        ) from interrupt


def test_an_interrupt_carried_by_another_error_is_raised_as_the_interrupt():
    dtw = lfd.create("dtw", "numba")
    with pytest.raises(KeyboardInterrupt) as caught:
        step(
            None,
            "quality",
            lambda dtw, recordings, results: _interrupted_in_compiled_code(dtw),
            dtw=dtw,
            recordings=[],
            results={},
        )
    assert caught.value.__cause__ is None


def test_any_other_error_of_a_stage_is_still_named_as_the_stages():
    dtw = lfd.create("dtw", "numba")

    def fails(dtw, recordings, results):
        raise SystemError("a real bug")

    with pytest.raises(StageError, match=r"dtw=numba \(NumbaDTW, plugin 'lfd_numba'\) failed in quality"):
        step(None, "quality", fails, dtw=dtw, recordings=[], results={})
