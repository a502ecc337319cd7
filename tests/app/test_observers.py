"""Observers never break the run they observe; stages that raise are named; progress reaches the hook.

Through a real pluggy manager and :func:`lfd.steps.step`, and through ``learn_arms`` with real stages.
"""

from __future__ import annotations

import itertools
import logging

import numpy as np
import pluggy
import pytest

import lfd
from lfd import hookimpl, hookspecs
from lfd.errors import DataError, PluginError, StageError
from lfd.learning.arms import LearningStages, learn_arms
from lfd.stages import DTW
from lfd.steps import notify, progress_of, step
from lfd.types import ArmStream, Distances, Recording


class Recorder:
    def __init__(self):
        self.seen: list[tuple[str, str]] = []

    @hookimpl
    def lfd_step_start(self, step, inputs):
        self.seen.append(("start", step))

    @hookimpl
    def lfd_step_end(self, step, inputs, outputs):
        self.seen.append(("end", step))

    @hookimpl
    def lfd_step_error(self, step, inputs, error):
        self.seen.append(("error", step))


class Raiser:
    @hookimpl
    def lfd_step_start(self, step, inputs):
        raise RuntimeError(f"cannot start {step}")

    @hookimpl
    def lfd_step_end(self, step, inputs, outputs):
        raise KeyError("outputs")

    @hookimpl
    def lfd_progress(self, task, done, total):
        raise ValueError("no terminal")


@pytest.fixture
def pm():
    manager = pluggy.PluginManager("lfd")
    manager.add_hookspecs(hookspecs)
    return manager


def test_a_raising_observer_is_a_warning_and_the_others_still_see_the_step(pm, caplog):
    recorder = Recorder()
    pm.register(recorder, name="lfd-recorder")
    pm.register(Raiser(), name="third-party-raiser")
    with caplog.at_level(logging.DEBUG, logger="lfd.observers"):
        out = step(pm.hook, "perceive", lambda seed, perception: lfd.types.Perceived(()), seed=0, perception=None)
        step(pm.hook, "perceive", lambda seed, perception: lfd.types.Perceived(()), seed=1, perception=None)
    assert out.scene == ()
    assert recorder.seen == [("start", "perceive"), ("end", "perceive")] * 2
    warnings = [r for r in caplog.records if r.levelno == logging.WARNING]
    assert [r.getMessage() for r in warnings] == [
        "observer 'third-party-raiser' failed in lfd_step_start (perceive) and is ignored: RuntimeError: cannot start "
        "perceive",
        "observer 'third-party-raiser' failed in lfd_step_end (perceive) and is ignored: KeyError: 'outputs'",
    ]
    assert all(r.exc_info for r in warnings)  # the traceback goes to lfd.log
    later = [r for r in caplog.records if r.levelno == logging.DEBUG]
    assert len(later) == 2  # the second step's failures: once per plugin and hook at WARNING, then DEBUG


def test_a_raising_progress_observer_does_not_break_the_computation(pm, caplog):
    pm.register(Raiser(), name="bar")
    progress = progress_of(pm.hook, "dtw left")
    with caplog.at_level(logging.WARNING, logger="lfd.observers"):
        progress(1, 2)
    assert "observer 'bar' failed in lfd_progress (dtw left) and is ignored: ValueError: no terminal" in caplog.text
    assert progress_of(None, "dtw") is None


def test_a_hook_wrapper_is_guarded_as_a_whole(pm, caplog):
    class Wrapper:
        @hookimpl(wrapper=True)
        def lfd_step_start(self, step, inputs):
            raise RuntimeError("wrapped")
            yield  # pragma: no cover (a generator, as pluggy wants)

    pm.register(Wrapper(), name="wrapper")
    with caplog.at_level(logging.WARNING, logger="lfd.observers"):
        notify(pm.hook, "lfd_step_start", step="load", inputs={})
    assert "observer 'a hook wrapper' failed in lfd_step_start (load) and is ignored: RuntimeError: wrapped" in (
        caplog.text
    )


def test_the_step_error_hooks_see_the_named_error(pm):
    recorder = Recorder()
    pm.register(recorder)
    with pytest.raises(DataError, match="too few"):
        step(
            pm.hook,
            "select",
            lambda **kw: (_ for _ in ()).throw(DataError("too few")),
            labels={"arm": "l"},
            series=[],
            times=[],
        )
    assert recorder.seen == [("start", "select"), ("error", "select")]


# --------------------------------------------------------------------------- stages that raise, through learn_arms
def _recordings(n: int = 3, samples: int = 30) -> list[Recording]:
    rng = np.random.default_rng(0)
    out = []
    for k in range(n):
        s = np.linspace(0, 1, samples)
        y = 0.1 * k + 0.01 * rng.normal(size=samples)
        pose = np.column_stack([s, y, 0.2 + 0 * s, 0 * s, 0 * s, 0 * s, 1 + 0 * s])
        out.append(Recording({"left": ArmStream(t=s * 2, pose=pose, gripper=np.zeros(samples, bool))}, name=f"r{k}"))
    return out


class RaisingDTW(DTW):
    def pairwise_block(self, rows, cols):
        return self._helper(len(rows))

    def _helper(self, n):
        return np.zeros((n, n, 7)) / {}[n]  # KeyError, two frames below the stage's method

    def path(self, a, b):
        return np.zeros((1, 2), int)


class NanDTW(RaisingDTW):
    def pairwise_block(self, rows, cols):
        return np.full((len(rows), len(cols), rows[0].shape[1]), np.nan)


def _stages(dtw: DTW) -> LearningStages:
    return LearningStages(
        dtw, lfd.create("compute", "local"), lfd.create("selector", "paper"), lfd.create("gmm", "numpy", n_components=2)
    )


def test_a_stage_raising_in_its_work_is_named_with_slot_method_and_step():
    with pytest.raises(
        StageError,
        match=r"^the dtw stage RaisingDTW failed in pairwise_block during step 'distances': KeyError: 3\. Expected a "
        r"result or an lfd error, received this exception from the stage's code \(its traceback is in the run's log "
        r"file\)\. Report it to the plugin's authors, or choose another dtw \(one of \[.*'numba'.*\]\)\.$",
    ) as info:
        learn_arms(_recordings(), _stages(RaisingDTW()), n_points=20)
    assert isinstance(info.value.__cause__, KeyError) and info.value.step == "distances"


def test_a_registered_stage_is_named_by_its_config_option():
    stages = _stages(lfd.create("dtw", "numba"))
    stages.gmm.fit = lambda X, progress=None: 1 / 0  # a broken fit, on the registered gmm=numpy object
    with pytest.raises(StageError, match=r"^gmm=numpy \(NumpyGMM, plugin 'lfd_numpy_gmm'\) failed in gmm during step"):
        learn_arms(_recordings(), stages, n_points=20)


def test_a_dtw_backend_returning_nan_is_refused():
    with pytest.raises(
        PluginError,
        match=r"DTW backend NanDTW \(through LocalCompute\) returned the distance nan between series 0 and 0 in "
        r"dimension 0: expected finite, non-negative DTW distances",
    ):
        learn_arms(_recordings(), _stages(NanDTW()), n_points=20)


@pytest.mark.parametrize("n_points", [0, -3, 100_000_000, 2.5])
def test_n_points_out_of_range_is_refused(n_points):
    with pytest.raises(lfd.errors.ParameterError, match=r"The 'n_points' parameter of learn_arms must be an int in "):
        learn_arms(_recordings(), _stages(lfd.create("dtw", "numba")), n_points=n_points)


def test_learning_from_no_recordings_is_refused():
    with pytest.raises(DataError, match=r"No recordings to learn from: learn_arms gave 0 recordings"):
        learn_arms([], _stages(lfd.create("dtw", "numba")))


def test_em_and_dtw_progress_reach_the_hook(pm):
    class Seen:
        def __init__(self):
            self.calls: dict[str, list[tuple[int, int]]] = {}

        @hookimpl
        def lfd_progress(self, task, done, total):
            self.calls.setdefault(task, []).append((done, total))

    seen = Seen()
    pm.register(seen)
    learn_arms(_recordings(), _stages(lfd.create("dtw", "numba")), n_points=20, hook=pm.hook)
    assert seen.calls["dtw left"][-1] == (1, 1)
    em = seen.calls["EM left"]
    assert em[0] == (1, 200) and em[-1] == (200, 200)
    assert all(b[0] >= a[0] for a, b in itertools.pairwise(em))  # never backwards


def test_distances_step_record_is_checked_even_without_observers():
    out = step(None, "distances", lambda series: Distances(np.zeros((1, 1, 7))), labels={"arm": "left"}, series=[])
    assert out.distances.shape == (1, 1, 7)


class Inputs:
    def __init__(self):
        self.inputs: list[dict] = []

    @hookimpl
    def lfd_step_start(self, step, inputs):
        self.inputs.append(dict(inputs))


def test_labels_reach_the_observers_and_never_the_step_function(pm):
    seen = Inputs()
    pm.register(seen)
    out = step(pm.hook, "distances", lambda series: Distances(np.zeros((1, 1, 7))), labels={"arm": "left"}, series=[])
    assert out.distances.shape == (1, 1, 7)  # the function took no arm
    assert seen.inputs == [{"arm": "left", "series": []}]


def test_a_step_without_its_labels_or_with_another_record_is_lfds_bug():
    with pytest.raises(
        TypeError,
        match=r"step 'distances' called with the labels \[\] .*expected the labels \['arm'\].*missing \['arm'\]",
    ):
        step(None, "distances", lambda series: Distances(np.zeros((1, 1, 7))), series=[])
    with pytest.raises(TypeError, match=r"called with the labels \['arm', 'source'\].*expected the labels \['arm'\]"):
        step(None, "distances", lambda series: None, labels={"arm": "l", "source": "x"}, series=[])
    with pytest.raises(TypeError, match=r"step 'load' returned Distances\('distances',\): expected the record Loaded"):
        step(None, "load", lambda: Distances(np.zeros((1, 1, 7))), labels={"source": "files"})


def test_every_steps_outputs_are_its_records_fields():
    from lfd.steps import STEPS

    for name, spec in STEPS.items():
        assert spec.outputs == spec.record._fields, name
    assert STEPS["gmm"].outputs == ("model", "log_likelihood", "scores")
