"""Declared hyper-parameter checks, in the manner of scikit-learn.

A stage declares ``_parameter_constraints = {"n_components": [Interval(int, 1, None), "bic"]}``;
:func:`validate_params` checks the stored attributes against it and raises
:class:`lfd.errors.ParameterError` with a message such as
"The 'n_components' parameter of NumpyGMM must be an int in [1, inf) or the str 'bic'. Got 0 instead."
"""

from __future__ import annotations

import numbers
from collections.abc import Collection
from dataclasses import dataclass
from typing import Any

from lfd.errors import ParameterError

__all__ = ["Interval", "Options", "check_param", "validate_params"]

_TYPE_NAMES = {int: "an int", float: "a float", str: "a str", bool: "a bool", list: "a list", dict: "a dict"}


@dataclass(frozen=True)
class Interval:
    """Numbers of ``kind`` (int or float) between ``low`` and ``high`` (None = unbounded)."""

    kind: type
    low: float | None
    high: float | None
    closed: str = "both"  # "both", "left", "right", "neither"

    def accepts(self, value: Any) -> bool:
        if isinstance(value, bool):
            return False
        if self.kind is int and not isinstance(value, numbers.Integral):
            return False
        if self.kind is float and not isinstance(value, numbers.Real):
            return False
        lo_ok = self.low is None or (value >= self.low if self.closed in ("both", "left") else value > self.low)
        hi_ok = self.high is None or (value <= self.high if self.closed in ("both", "right") else value < self.high)
        return lo_ok and hi_ok

    def __str__(self) -> str:
        left = "[" if self.closed in ("both", "left") and self.low is not None else "("
        right = "]" if self.closed in ("both", "right") and self.high is not None else ")"
        lo = "-inf" if self.low is None else f"{self.low:g}"
        hi = "inf" if self.high is None else f"{self.high:g}"
        return f"{_TYPE_NAMES[self.kind]} in {left}{lo}, {hi}{right}"


@dataclass(frozen=True)
class Options:
    """One of a fixed set of values."""

    values: tuple[Any, ...]

    def accepts(self, value: Any) -> bool:
        return any(value == v and type(value) is type(v) for v in self.values)

    def __str__(self) -> str:
        return "one of " + ", ".join(repr(v) for v in self.values)


def _accepts(constraint: Any, value: Any) -> bool:
    if constraint is None:
        return value is None
    if isinstance(constraint, (Interval, Options)):
        return constraint.accepts(value)
    if isinstance(constraint, str):
        return value == constraint
    if constraint is float:
        return isinstance(value, numbers.Real) and not isinstance(value, bool)
    if constraint is int:
        return isinstance(value, numbers.Integral) and not isinstance(value, bool)
    if constraint is list:
        return isinstance(value, (list, tuple)) or type(value).__name__ == "ListConfig"
    if constraint is dict:
        return isinstance(value, dict) or type(value).__name__ == "DictConfig"
    return isinstance(value, constraint)


def _describe(constraint: Any) -> str:
    if constraint is None:
        return "None"
    if isinstance(constraint, str):
        return f"the str {constraint!r}"
    if isinstance(constraint, type):
        return _TYPE_NAMES.get(constraint, f"an instance of {constraint.__name__}")
    return str(constraint)


def check_param(owner: str, name: str, value: Any, constraints: list[Any]) -> None:
    """Raise :class:`ParameterError` unless ``value`` meets one of ``constraints``."""
    if any(_accepts(c, value) for c in constraints):
        return
    allowed = [_describe(c) for c in constraints]
    text = allowed[0] if len(allowed) == 1 else ", ".join(allowed[:-1]) + " or " + allowed[-1]
    raise ParameterError(f"The {name!r} parameter of {owner} must be {text}. Got {value!r} instead.")


def validate_params(obj: Any, names: Collection[str] | None = None) -> None:
    """Check every declared parameter of a stage object (see module docstring).

    ``names``, when given, are the parameters ``obj`` takes: a constraint that a slot's contract
    declares for all its implementations (``DTW``'s ``cost``) is skipped by one without that option.
    """
    for name, constraints in getattr(obj, "_parameter_constraints", {}).items():
        if names is None or name in names:
            check_param(type(obj).__name__, name, getattr(obj, name), constraints)
