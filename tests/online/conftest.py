"""Fixtures of the online tests: the synthetic assembly task of synthetic_task.py."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def _load(name: str):
    spec = importlib.util.spec_from_file_location(f"lfd_online_tests_{name}", HERE / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def synth():
    """The module that builds synthetic recordings, arm results, tasks and scenes."""
    return _load("synthetic_task")


@pytest.fixture(scope="session")
def assembly(synth):
    """The segmented synthetic assembly task (left: A on C, right: B next to C)."""
    return synth.task(seed=0)
