"""The plugin manager, the registry and the public create/available names."""

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError, PluginError
from lfd.plugins import Registry
from lfd.stages import DTW, Selector


def test_builtin_selector_is_registered_through_entry_points():
    assert "paper" in lfd.available("selector")


def test_unknown_name_lists_available():
    with pytest.raises(
        PluginError,
        match=r"Unknown selector implementation 'papr': expected one of \[.*'paper'.*\].*"
        r"Did you mean 'paper'\?",
    ):
        lfd.create("selector", "papr")


def test_unknown_slot():
    with pytest.raises(PluginError, match=r"Unknown slot 'dwt': expected one of"):
        lfd.available("dwt")


def test_unknown_parameter_is_refused():
    with pytest.raises(ParameterError, match=r"Unknown parameter\(s\) \['dimz'\] for selector=paper"):
        lfd.create("selector", "paper", dimz="all")


def test_parameter_value_is_checked():
    with pytest.raises(
        ParameterError,
        match=r"The 'dims' parameter of PaperSelector must be one of 'all', 'position'. "
        r"Got 'xyz' instead.",
    ):
        lfd.create("selector", "paper", dims="xyz")


def test_registry_refuses_wrong_class_and_slot():
    reg = Registry()
    reg._current_plugin = "mine"
    with pytest.raises(
        PluginError,
        match=r"Plugin 'mine' registers 'x' for slot 'dtw' with .*expected a subclass of "
        r"lfd.stages.DTW",
    ):
        reg.add("dtw", "x", Selector)
    with pytest.raises(PluginError, match=r"unknown slot 'dtww'"):
        reg.add("dtww", "x", Selector)


def test_registry_refuses_duplicate_names():
    class A(DTW):
        def pairwise_block(self, rows, cols):
            return np.zeros((len(rows), len(cols), 1))

        def path(self, a, b):
            return np.zeros((1, 2), int)

    class B(A):
        pass

    reg = Registry()
    reg._current_plugin = "first"
    reg.add("dtw", "same", A)
    reg._current_plugin = "second"
    with pytest.raises(PluginError, match=r"Two plugins register dtw=same: 'first' and 'second'"):
        reg.add("dtw", "same", B)


def test_broken_plugin_is_reported_and_skipped(monkeypatch):
    import importlib.metadata

    import lfd.plugins as plugins

    real = importlib.metadata.entry_points

    class BrokenEntryPoint:
        name = "broken_thing"
        value = "does_not_exist_module"

        def load(self):
            raise ImportError("No module named 'does_not_exist_module'")

    def fake_entry_points(group):
        return list(real(group=group)) + [BrokenEntryPoint()]

    monkeypatch.setattr(plugins.importlib.metadata, "entry_points", fake_entry_points)
    plugins.get_plugin_manager.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="lfd plugin 'broken_thing'.*failed to load and is skipped"):
            pm = plugins.get_plugin_manager()
        registry = pm.lfd_registry
        assert "paper" in registry.names("selector")
        with pytest.raises(PluginError, match="Plugin 'broken_thing' failed to load"):
            registry.get("selector", "nope")
    finally:
        plugins.get_plugin_manager.cache_clear()
