"""The base of every stage (:class:`Stage`) and :func:`check_is_fitted`; both are public as ``lfd.stages.*``."""

from __future__ import annotations

import inspect
from abc import ABC
from typing import Any, ClassVar

from lfd.errors import NotFittedError, ParameterError
from lfd.params import validate_params

__all__ = ["Stage", "check_is_fitted"]


class Stage(ABC):  # noqa: B024 (no abstract method of its own: the slot bases below declare them)
    """Base of every stage: parameters, ``get_params``, a readable ``repr``."""

    slot: ClassVar[str] = ""
    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {}

    @classmethod
    def param_names(cls) -> list[str]:
        """The constructor's keyword names: exactly the YAML keys of this stage."""
        sig = inspect.signature(cls.__init__)
        kinds = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
        return [p.name for p in sig.parameters.values() if p.name != "self" and p.kind in kinds]

    @classmethod
    def default_params(cls) -> dict[str, Any]:
        """Constructor defaults (used to generate a config option for plugins without a YAML)."""
        sig = inspect.signature(cls.__init__)
        return {
            p.name: p.default
            for p in sig.parameters.values()
            if p.name != "self" and p.default is not inspect.Parameter.empty
        }

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The hyper-parameters by name, as scikit-learn's ``get_params``.

        Parameters
        ----------
        deep : bool, default True
            Also list the parameters of nested objects that have ``get_params``
            (a stage given as a parameter) as ``<name>__<key>``.
        """
        out: dict[str, Any] = {}
        for name in self.param_names():
            value = getattr(self, name)
            if deep and hasattr(value, "get_params") and not isinstance(value, type):
                out.update((f"{name}__{key}", v) for key, v in value.get_params().items())
            out[name] = value
        return out

    def set_params(self, **params: Any) -> Stage:
        """Set hyper-parameters by name (``<name>__<key>`` for nested objects) and return ``self``.

        The new values are checked like :func:`lfd.create` checks them; on a
        :class:`~lfd.errors.ParameterError` the stage keeps its earlier values.
        """
        if not params:
            return self
        names = self.param_names()
        direct: dict[str, Any] = {}
        nested: dict[str, dict[str, Any]] = {}
        unknown = []
        for key, value in params.items():
            name, delim, sub = key.partition("__")
            inner = getattr(self, name, None) if name in names else None
            if name not in names or (delim and sub not in _deep_names(inner)):
                unknown.append(key)
            elif delim:
                nested.setdefault(name, {})[sub] = value
            else:
                direct[name] = value
        if unknown:
            raise ParameterError(
                f"Unknown parameter(s) {sorted(unknown)} for {type(self).__name__}: expected some of "
                f"{list(self.get_params(deep=True))}, received {sorted(params)}. Use one of the expected names "
                "(a nested object's as <name>__<key>); get_params() lists them with their current values."
            )
        before = {name: getattr(self, name) for name in direct}
        for name, value in direct.items():
            setattr(self, name, value)
        try:
            self.validate_params()
            for name, sub_params in nested.items():
                getattr(self, name).set_params(**sub_params)
        except ParameterError:
            for name, value in before.items():
                setattr(self, name, value)
            raise
        return self

    def validate_params(self) -> None:
        """Check the declared constraints of this stage's parameters (its constructor's keywords)."""
        validate_params(self, self.param_names())

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params(deep=False).items())
        return f"{type(self).__name__}({args})"


def _deep_names(obj: Any) -> set[str]:
    """The (deep) parameter names of a nested object; none for a plain value."""
    if not hasattr(obj, "get_params") or not hasattr(obj, "set_params") or isinstance(obj, type):
        return set()
    return set(obj.get_params())


def check_is_fitted(stage: Stage, attribute: str) -> None:
    """Raise :class:`NotFittedError` if ``stage`` has no ``attribute`` yet."""
    if getattr(stage, attribute, None) is None:
        raise NotFittedError(
            f"This {type(stage).__name__} is not fitted yet: expected {attribute!r} to be set by fit(), "
            "received an unfitted object. Call fit(X) before using it."
        )
