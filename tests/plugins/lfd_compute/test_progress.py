"""ProgressBar: an lfd_progress observer that draws tqdm bars (rate, time left) only on terminals."""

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


def frames(term: FakeTerminal) -> list[str]:
    return [f for f in term.getvalue().replace("\n", "\r").split("\r") if f.strip()]


def test_draws_a_bar_with_rate_and_time_left_through_the_hook_on_a_terminal():
    term = FakeTerminal()
    pm = manager_with(ProgressBar(stream=term, delay=0))
    for done in range(1, 5):
        pm.hook.lfd_progress(task="dtw left", done=done, total=4)
    last = frames(term)[-1]
    assert last.startswith("dtw left: 100%|") and "| 4/4 [" in last
    assert "block/s]" in last  # the rate, in the task's unit
    assert any("<" in f for f in frames(term))  # elapsed<remaining: the time left
    assert term.getvalue().endswith("\n")  # the finished bar stays, on its own line


def test_silent_when_not_a_terminal():
    pipe = io.StringIO()
    manager_with(ProgressBar(stream=pipe, delay=0)).hook.lfd_progress(task="dtw", done=1, total=2)
    assert pipe.getvalue() == ""


def test_short_tasks_draw_nothing():
    term = FakeTerminal()
    bar = ProgressBar(stream=term)  # the default delay: a task of less than about a second gets no bar
    for done in range(1, 101):
        bar.lfd_progress(task="EM left", done=done, total=100)
    assert term.getvalue() == ""


def test_each_task_has_its_own_bar_and_a_rerun_starts_a_new_one():
    term = FakeTerminal()
    bar = ProgressBar(stream=term, delay=0)
    bar.lfd_progress(task="EM left", done=5, total=200)
    bar.lfd_progress(task="preview", done=1, total=10)
    assert set(bar._bars) == {"EM left", "preview"}
    bar.lfd_progress(task="EM left", done=1, total=200)  # backwards: the same task started again
    assert bar._bars["EM left"].n == 1
    bar.close()
    assert bar._bars == {}
    units = {f.split(":")[0]: f.rsplit(", ", 1)[-1] for f in frames(term)}
    assert units["EM left"].endswith("it/s]") and units["preview"].endswith("tick/s]")


def test_follows_a_real_blockwise_computation(toy_dtw, series):
    term = FakeTerminal()
    pm = manager_with(ProgressBar(stream=term, delay=0))
    LocalCompute(block_size=5).pairwise(
        toy_dtw, series, progress=lambda done, total: pm.hook.lfd_progress(task="dtw right", done=done, total=total)
    )
    assert "dtw right: 100%|" in frames(term)[-1] and "| 6/6 [" in frames(term)[-1]


def test_the_installed_plugin_draws_the_runs_progress_on_a_terminal(monkeypatch):
    import lfd_compute
    from lfd.plugins import get_plugin_manager

    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    monkeypatch.setattr(lfd_compute._BAR, "delay", 0)
    get_plugin_manager().hook.lfd_progress(task="acquire", done=2, total=2)
    assert "acquire: 100%|" in frames(term)[-1] and "teacher/s]" in frames(term)[-1]
