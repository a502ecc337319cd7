"""ProgressBar: an lfd_progress observer that draws only on terminals."""

from __future__ import annotations

import io

import pluggy

from lfd import hookspecs
from lfd_compute.local import LocalCompute
from lfd_compute.progress import ProgressBar


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def manager_with(bar: ProgressBar) -> pluggy.PluginManager:
    pm = pluggy.PluginManager("lfd")
    pm.add_hookspecs(hookspecs)
    pm.register(bar)  # validates the hookimpl against the lfd_progress spec
    return pm


def test_draws_a_bar_through_the_hook_on_a_terminal():
    term = FakeTerminal()
    pm = manager_with(ProgressBar(stream=term, width=10))
    for done in range(1, 5):
        pm.hook.lfd_progress(task="dtw left", done=done, total=4)
    frames = term.getvalue().split("\r")[1:]
    assert frames == [
        "dtw left [##........] 1/4  25%",
        "dtw left [#####.....] 2/4  50%",
        "dtw left [#######...] 3/4  75%",
        "dtw left [##########] 4/4 100%\n",
    ]


def test_silent_when_not_a_terminal():
    pipe = io.StringIO()
    manager_with(ProgressBar(stream=pipe)).hook.lfd_progress(task="dtw", done=1, total=2)
    assert pipe.getvalue() == ""


def test_redraws_only_when_the_percentage_changes():
    term = FakeTerminal()
    bar = ProgressBar(stream=term)
    for done in range(1, 1001):
        bar.lfd_progress(task="dtw", done=done, total=1000)
    assert term.getvalue().count("\r") == 101  # 0 %, 1 %, ..., 100 %
    assert term.getvalue().endswith("1000/1000 100%\n")


def test_follows_a_real_blockwise_computation(toy_dtw, series):
    term = FakeTerminal()
    pm = manager_with(ProgressBar(stream=term, width=6))
    LocalCompute(block_size=5).pairwise(
        toy_dtw, series, progress=lambda done, total: pm.hook.lfd_progress(task="dtw right", done=done, total=total)
    )
    assert term.getvalue().split("\r")[-1] == "dtw right [######] 6/6 100%\n"


def test_the_installed_plugin_draws_the_runs_progress_on_a_terminal(monkeypatch):
    from lfd.plugins import get_plugin_manager

    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    get_plugin_manager().hook.lfd_progress(task="dtw", done=2, total=2)
    assert term.getvalue().endswith("dtw [" + "#" * 30 + "] 2/2 100%\n")
