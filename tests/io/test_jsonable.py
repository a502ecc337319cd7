"""The one JSON rule (lfd/io/jsonable.py): strict JSON, NaN and infinities written as null."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfd.io.export_files import write_files
from lfd.io.jsonable import dumps, jsonable
from lfd.io.library import TaskLibrary


def strict_loads(text: str) -> Any:
    """``json.loads`` that refuses ``NaN``, ``Infinity`` and ``-Infinity`` (they are not JSON)."""

    def refuse(constant: str) -> None:
        raise AssertionError(f"non-JSON constant {constant!r} in the text")

    return json.loads(text, parse_constant=refuse)


def test_the_strict_reader_refuses_what_python_writes_by_default():
    with pytest.raises(AssertionError, match="non-JSON constant 'NaN'"):
        strict_loads(json.dumps({"x": float("nan")}))


def test_non_finite_numbers_become_null_everywhere():
    value = {
        "nan": float("nan"),
        "inf": float("inf"),
        "numpy": np.float32("-inf"),
        "array": np.array([[1.0, np.nan], [np.inf, 2.5]]),
        "nested": ({"deep": [np.nan, 1]},),
        "finite": np.float64(0.25),
    }
    back = strict_loads(dumps(value))
    assert back == {
        "nan": None,
        "inf": None,
        "numpy": None,
        "array": [[1.0, None], [None, 2.5]],
        "nested": [{"deep": [None, 1]}],
        "finite": 0.25,
    }


def test_numpy_paths_and_keys_become_plain_json():
    value = {1: np.int64(3), "flag": np.bool_(True), "path": Path("a") / "b", "ints": np.arange(3)}
    out = jsonable(value)
    assert out == {"1": 3, "flag": True, "path": str(Path("a") / "b"), "ints": [0, 1, 2]}
    assert type(out["1"]) is int and type(out["flag"]) is bool


def test_other_values_are_their_repr_or_refused_when_strict():
    class Thing:
        def __repr__(self) -> str:
            return "Thing()"

    assert jsonable({"x": Thing()}) == {"x": "Thing()"}
    with pytest.raises(TypeError, match="Thing"):
        jsonable({"x": [Thing()]}, strict=True)


def test_dumps_fails_loudly_on_a_nan_that_bypassed_jsonable(monkeypatch):
    import lfd.io.jsonable as module

    monkeypatch.setattr(module, "jsonable", lambda value, strict=False: value)  # a converter that let NaN through
    with pytest.raises(ValueError, match="not JSON compliant"):
        module.dumps({"x": float("nan")})


def test_dumps_layouts():
    assert dumps({"a": [1, 2]}, compact=True) == '{"a":[1,2]}'
    assert dumps({"a": 1}, indent=2) == '{\n  "a": 1\n}'


def test_the_library_stores_a_nan_provenance_as_null(tmp_path, assembly):
    task = dataclasses.replace(assembly, provenance={"rmse": float("nan"), "ok": 1.5})
    with TaskLibrary(tmp_path / "lib.sqlite") as lib:
        lib.add(task)
        assert lib.get(task.name).provenance == {"rmse": None, "ok": 1.5}


def test_the_exported_task_json_is_strict(tmp_path, assembly):
    task = dataclasses.replace(assembly, provenance={"score": np.float64("nan")})
    meta = write_files(task, tmp_path)[-1]
    assert strict_loads(meta.read_text())["provenance"] == {"score": None}
