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


# --------------------------------------------------------------------------- broken third-party plugins
class FakeEntryPoint:
    """An ``lfd`` entry point of a third-party package (no distribution: not lfd's own)."""

    dist = None

    def __init__(self, name, module=None, raises=None):
        self.name, self.value, self._module, self._raises = name, f"{name}_module", module, raises

    def load(self):
        if self._raises is not None:
            raise self._raises
        return self._module


class OkDTW(DTW):
    def pairwise_block(self, rows, cols):
        return np.zeros((len(rows), len(cols), rows[0].shape[1]))

    def path(self, a, b):
        return np.zeros((1, 2), int)


class BrokenInitDTW(OkDTW):
    def __init__(self, factor: float = 1.0):
        self.factor = factor / 0


def plugin_module(register, **hooks):
    """A plugin module object: ``register(registry)`` as its lfd_register hook, and other hook functions."""
    import types

    import lfd

    module = types.SimpleNamespace(lfd_register=lfd.hookimpl(lambda registry: register(registry)))
    for name, fn in hooks.items():
        setattr(module, name, lfd.hookimpl(fn))
    return module


@pytest.fixture
def third_party(monkeypatch):
    """``third_party(*entry_points)``: the plugin manager rebuilt with these entry points after lfd's own."""
    import importlib.metadata

    import lfd.plugins as plugins

    real = importlib.metadata.entry_points

    def install(*eps):
        monkeypatch.setattr(plugins.importlib.metadata, "entry_points", lambda group: [*eps, *real(group=group)])
        plugins.get_plugin_manager.cache_clear()

    yield install
    plugins.get_plugin_manager.cache_clear()


def test_a_plugin_taking_a_builtin_name_is_skipped_not_fatal(third_party):
    import lfd_numba

    # "aaa" sorts before lfd_numba: the built-ins still load first, so the third party is the one skipped
    third_party(FakeEntryPoint("aaa", plugin_module(lambda r: r.add("dtw", "numba", OkDTW))))
    with pytest.warns(
        RuntimeWarning,
        match=r"lfd plugin 'aaa' failed to register and is skipped: PluginError: Two plugins register dtw=numba: "
        r"'lfd_numba' and 'aaa'\. Rename one of them\.",
    ):
        names = lfd.available("dtw")
    assert "numba" in names
    assert lfd.create("dtw", "numba").__class__.__module__.startswith(lfd_numba.__name__)


@pytest.mark.parametrize(
    ("register", "why"),
    [
        (lambda r: r.add("dtww", "x", OkDTW), r"PluginError: Plugin 'bad' registers 'x' for an unknown slot 'dtww'"),
        (
            lambda r: r.add("dtw", "x", Selector),
            r"PluginError: Plugin 'bad' registers 'x' for slot 'dtw' with .*expected a subclass of lfd\.stages\.DTW",
        ),
        (lambda r: r.add("dtw", "x", 42), r"PluginError: Plugin 'bad' registers 'x' for slot 'dtw' with 42"),
        (lambda r: 1 / 0, r"ZeroDivisionError: division by zero"),
        (lambda r: (_ for _ in ()).throw(SystemExit(0)), r"SystemExit: 0"),
    ],
)
def test_a_plugin_that_fails_to_register_is_skipped_whole(third_party, register, why):
    def both(registry):
        registry.add("dtw", "bad_first", OkDTW)  # registered before the failure: rolled back with the plugin
        register(registry)

    third_party(FakeEntryPoint("bad", plugin_module(both, lfd_progress=lambda task, done, total: None)))
    with pytest.warns(RuntimeWarning, match=r"lfd plugin 'bad' failed to register and is skipped: " + why):
        pm = lfd.plugins.get_plugin_manager()
    assert "bad_first" not in lfd.available("dtw") and "numba" in lfd.available("dtw")
    assert not pm.has_plugin("bad")  # its observer hooks are gone too
    with pytest.raises(PluginError, match=r"Unknown dtw implementation 'bad_first'.*Plugin 'bad' failed to load: "):
        lfd.create("dtw", "bad_first")


@pytest.mark.parametrize(
    ("raises", "why"),
    [
        (SystemExit(3), r"SystemExit: 3"),
        (SystemExit("usage: mine [-h]"), r"SystemExit: usage: mine \[-h\]"),
        (ImportError("No module named 'x'"), r"ImportError: No module named 'x'"),
    ],
)
def test_a_plugin_that_exits_or_fails_at_import_is_skipped(third_party, raises, why):
    third_party(FakeEntryPoint("exits", raises=raises))
    match = r"lfd plugin 'exits' \(exits_module\) failed to load and is skipped: " + why
    with pytest.warns(RuntimeWarning, match=match):
        assert "paper" in lfd.available("selector")


def test_ctrl_c_during_a_plugins_import_is_not_swallowed(third_party):
    third_party(FakeEntryPoint("slow", raises=KeyboardInterrupt()))
    with pytest.raises(KeyboardInterrupt):
        lfd.available("dtw")


def test_a_plugin_with_a_misspelt_hook_is_skipped(third_party):
    third_party(FakeEntryPoint("typo", plugin_module(lambda r: None, lfd_step_ends=lambda step: None)))
    with pytest.warns(RuntimeWarning, match=r"lfd plugin 'typo' \(typo_module\) failed to load.*lfd_step_ends"):
        pm = lfd.plugins.get_plugin_manager()
    assert not pm.has_plugin("typo") and "numba" in lfd.available("dtw")


def test_a_stage_raising_in_its_constructor_is_named(third_party):
    from lfd.errors import StageError

    third_party(FakeEntryPoint("mine", plugin_module(lambda r: r.add("dtw", "mine", BrokenInitDTW))))
    with pytest.raises(
        StageError,
        match=r"dtw=mine \(BrokenInitDTW, plugin 'mine'\) failed in __init__: ZeroDivisionError: float division by "
        r"zero\. Expected a result or an lfd error, .* choose another dtw \(one of \[.*'numba'.*\]\)\.",
    ) as info:
        lfd.create("dtw", "mine", factor=2.0)
    assert isinstance(info.value.__cause__, ZeroDivisionError) and info.value.cause is info.value.__cause__
    assert (info.value.slot, info.value.name, info.value.method) == ("dtw", "mine", "__init__")
