"""Declared parameter checks give scikit-learn style messages."""

import pytest

from lfd.errors import ParameterError
from lfd.params import Interval, Options, check_param


def test_interval_message():
    with pytest.raises(
        ParameterError,
        match=r"The 'n_components' parameter of NumpyGMM must be an int in \[1, inf\) "
        r"or the str 'bic'. Got 0 instead.",
    ):
        check_param("NumpyGMM", "n_components", 0, [Interval(int, 1, None), "bic"])


def test_accepts_valid_values():
    check_param("X", "k", 3, [Interval(int, 1, None), "bic"])
    check_param("X", "k", "bic", [Interval(int, 1, None), "bic"])
    check_param("X", "tol", 0.5, [Interval(float, 0, 1, closed="neither")])
    check_param("X", "w", None, [Interval(int, 1, None), None])


def test_bool_is_not_an_int():
    with pytest.raises(ParameterError, match="must be an int in"):
        check_param("X", "k", True, [Interval(int, 1, None)])


def test_options_message():
    with pytest.raises(ParameterError, match=r"must be one of 'squared', 'absolute'. Got 'l1' instead."):
        check_param("NumbaDTW", "cost", "l1", [Options(("squared", "absolute"))])


def test_open_interval_bounds():
    with pytest.raises(ParameterError, match=r"a float in \(0, 1\)"):
        check_param("X", "p", 1.0, [Interval(float, 0, 1, closed="neither")])
