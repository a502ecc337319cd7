"""One conformance suite for every registered implementation of every slot.

Parametrised over ``lfd.plugins.get_registry().implementations()``: the built-in
plugins and whatever third-party package is installed (``dtw=banded`` from
``plugins/third_party_example``). Each implementation must

- construct with its defaults (plus a small real path where it needs one) and have a readable ``repr``;
- round-trip ``get_params`` / ``set_params`` and be cloned by ``sklearn.base.clone``;
- refuse an unknown parameter name and a wrong-typed value with :class:`lfd.errors.ParameterError`;
- honour its slot's contract (:mod:`lfd.stages`) on a small real input.

An implementation whose optional dependency is missing raises
:class:`lfd.errors.StageUnavailableError`; its contract case is skipped with that message.
"""

from __future__ import annotations

import contextlib
import importlib.util
import inspect
import json
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import ModuleType
from typing import Any, ClassVar

import numpy as np
import pytest

import lfd
from lfd.errors import ParameterError, StageUnavailableError
from lfd.params import Interval, Options, check_param
from lfd.plugins import Implementation, get_registry
from lfd.stages import CONTRACTS, SLOTS, Stage
from lfd.types import ExecutionReport, ObjectObservation, Recording, Segmentation, Selection, Task

IMPLEMENTATIONS = get_registry().implementations()
IDS = [f"{impl.slot}={impl.name}" for impl in IMPLEMENTATIONS]
TESTS = Path(__file__).resolve().parent

#: Small but real configurations for the contract runs (the defaults are sized for the full flow).
SMALL = {
    ("source", "sim"): {"n_teachers": 1, "rate_hz": 50.0, "mistake_probability": 0.0},
    ("compute", "dask"): {"processes": False, "n_workers": 1},  # an in-process LocalCluster: no worker start-up
    ("executor", "pybullet"): {"fps": 2.0, "width": 64, "height": 48, "render": False},
}
SLOW = {("source", "sim"), ("executor", "pybullet"), ("dtw", "tslearn")}  # tslearn compiles its numba kernels


def _params(impls: list[Implementation]) -> list[Any]:
    return [
        pytest.param(i, id=f"{i.slot}={i.name}", marks=[pytest.mark.slow] if (i.slot, i.name) in SLOW else [])
        for i in impls
    ]


# --------------------------------------------------------------------------- small real inputs
@dataclass
class Inputs:
    """Files and data the stages are run on, made once per module in a temporary folder."""

    folder: Path

    @cached_property
    def synthetic(self) -> list[Recording]:
        """Four deterministic one-arm recordings (one of them an outlier)."""
        return lfd.create("source", "synthetic", n_recordings=4, n_samples=40, seed=0).load()

    @cached_property
    def csv_folder(self) -> Path:
        """Two CSV recordings ``t, x, y, z, qx, qy, qz, qw, gripper`` (the layout most users have)."""
        folder = self.folder / "csv"
        folder.mkdir()
        for i, rec in enumerate(self.synthetic[:2]):
            s = rec.arms["left"]
            rows = np.column_stack([s.t, s.pose, s.gripper.astype(float)])
            lines = ["t,x,y,z,qx,qy,qz,qw,gripper"] + [",".join(f"{v:.9g}" for v in row) for row in rows]
            (folder / f"demo-{i}.csv").write_text("\n".join(lines) + "\n")
        return folder

    @cached_property
    def mcap_folder(self) -> Path:
        """Two lfd recording files (MCAP)."""
        from lfd.io.recordings import save_recording

        folder = self.folder / "mcap"
        folder.mkdir()
        for i, rec in enumerate(self.synthetic[:2]):
            save_recording(rec, folder / f"rec-{i + 1:06d}-{rec.name}.mcap")
        return folder

    @cached_property
    def lerobot_folder(self) -> Path:
        """Two recordings as a LeRobot dataset (v3.0 layout)."""
        from lfd.io.lerobot import write_dataset

        return write_dataset(self.synthetic[:2], self.folder / "lerobot")

    @cached_property
    def scene_json(self) -> Path:
        path = self.folder / "scene.json"
        objects = [{"name": o.name, "pose": o.pose.tolist(), "size": o.size.tolist()} for o in self.cell_scene]
        path.write_text(json.dumps({"objects": objects}))
        return path

    @cached_property
    def tabletop(self) -> np.ndarray:
        """A synthetic top-down cloud (N, 3) of the cell's table with its boxes A, B, C (robot frame)."""
        from tests.plugins.lfd_rgbd.clouds import tabletop

        return tabletop()

    @cached_property
    def cloud_pcd(self) -> Path:
        from tests.plugins.lfd_rgbd.clouds import write_pcd

        return write_pcd(self.folder / "view.pcd", self.tabletop, "binary")

    @cached_property
    def synth(self) -> ModuleType:
        """``tests/**/synthetic_task.py``: the assembly task of the simulated cell, built in numpy."""
        found = sorted(TESTS.glob("**/synthetic_task.py"))
        if not found:
            pytest.skip("the synthetic assembly helper tests/**/synthetic_task.py is not there")
        spec = importlib.util.spec_from_file_location("lfd_conformance_synthetic_task", found[0])
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)  # type: ignore[union-attr]
        return module

    @cached_property
    def assembly(self) -> tuple[list[Recording], dict[str, Any]]:
        """Three two-arm demonstrations of the assembly and per arm an ArmResult that selected the first two."""
        recordings = [self.synth.recording(seed) for seed in (0, 1, 2)]
        return recordings, self.synth.arm_results(recordings, (0, 1), 100)

    @cached_property
    def task(self) -> Task:
        from lfd.learning.task import assemble_task

        recordings, arms = self.assembly
        return assemble_task("assembly", lfd.create("segmenter", "gripper").segment(recordings, arms), arms)

    @cached_property
    def cell_scene(self) -> tuple[ObjectObservation, ...]:
        return tuple(self.synth.scene(0.0))


@pytest.fixture(scope="module")
def inputs(tmp_path_factory: pytest.TempPathFactory) -> Inputs:
    return Inputs(tmp_path_factory.mktemp("conformance"))


def required_params(impl: Implementation, inputs: Inputs) -> dict[str, Any]:
    """What a stage needs beyond its defaults: a real path for the stages that read files."""
    names = impl.cls.param_names()
    if "path" in names and impl.slot == "source":
        folders = {"mcap": inputs.mcap_folder, "lerobot": inputs.lerobot_folder}
        return {"path": str(folders.get(impl.name) or inputs.csv_folder)}
    if "path" in names and impl.slot == "scene" and impl.name == "cloud":
        return {"path": str(inputs.cloud_pcd), "frame": "robot"}
    if "path" in names and impl.slot == "scene":
        return {"path": str(inputs.scene_json)}
    sig = inspect.signature(impl.cls.__init__)
    missing = [
        p.name
        for p in sig.parameters.values()
        if p.name != "self" and p.default is inspect.Parameter.empty and p.kind is not p.VAR_KEYWORD
    ]
    if missing:
        pytest.skip(f"{impl.slot}={impl.name} needs {missing} and this suite knows no small input for them")
    return {}


def construct(impl: Implementation, inputs: Inputs) -> Stage:
    return impl.cls(**required_params(impl, inputs))


@pytest.fixture
def stage(request: pytest.FixtureRequest, inputs: Inputs) -> Iterator[Stage]:
    built = construct(request.param, inputs)
    yield built
    close = getattr(built, "close", None)
    if callable(close):
        close()


def wrong_typed(constraints: list[Any]) -> Any:
    """A value whose type the first constraint rejects (and that no other constraint accepts)."""
    first = constraints[0]
    if first is bool or (isinstance(first, Options) and all(isinstance(v, bool) for v in first.values)):
        candidates: tuple[Any, ...] = ("yes", 12345)
    elif isinstance(first, Interval) or first in (int, float, list, dict):
        candidates = ("abc", [1.5])
    else:  # str, a literal str, Options of str, a path type, None
        candidates = (12345, [1.5])
    for value in (*candidates, object()):
        try:
            check_param("owner", "name", value, constraints)
        except ParameterError:
            return value
    raise AssertionError(f"no wrong-typed value found for {constraints}")


# --------------------------------------------------------------------------- the registry
def test_every_slot_has_an_implementation_and_installed_plugins_are_registered():
    registry = get_registry()
    assert registry.broken == {}, f"plugins failed to load: {registry.broken}"
    assert {impl.slot for impl in IMPLEMENTATIONS} == set(SLOTS)
    if importlib.util.find_spec("lfd_banded_dtw") is not None:  # plugins/third_party_example, installed in CI
        assert ("dtw", "banded") in {(i.slot, i.name) for i in IMPLEMENTATIONS}


@pytest.mark.parametrize("impl", _params(IMPLEMENTATIONS))
def test_every_parameter_has_a_declared_constraint(impl: Implementation):
    assert issubclass(impl.cls, CONTRACTS[impl.slot]) and impl.cls.slot == impl.slot
    undeclared = set(impl.cls.param_names()) - set(impl.cls._parameter_constraints)
    unknown = set(impl.cls._parameter_constraints) - set(impl.cls.param_names())
    assert not undeclared and not unknown, (undeclared, unknown)


# --------------------------------------------------------------------------- parameters
@pytest.mark.parametrize("stage", IMPLEMENTATIONS, ids=IDS, indirect=True)
def test_constructs_with_defaults_and_reads_back(stage: Stage, inputs: Inputs):
    cls = type(stage)
    impl = next(i for i in IMPLEMENTATIONS if i.cls is cls)
    required = required_params(impl, inputs)
    assert stage.get_params() == {**cls.default_params(), **required}
    created = lfd.create(impl.slot, impl.name, **required)
    assert type(created) is cls and created.get_params() == stage.get_params()
    args = ", ".join(f"{k}={v!r}" for k, v in stage.get_params().items())
    assert repr(stage) == f"{cls.__name__}({args})"


@pytest.mark.parametrize("stage", IMPLEMENTATIONS, ids=IDS, indirect=True)
def test_get_params_round_trip(stage: Stage):
    cls = type(stage)
    params = stage.get_params()
    assert list(params) == cls.param_names()
    assert stage.get_params(deep=False) == params == stage.get_params(deep=True)  # no nested stage objects
    assert cls(**params).get_params() == params
    assert stage.set_params(**params) is stage and stage.get_params() == params
    assert stage.set_params() is stage


@pytest.mark.parametrize("stage", IMPLEMENTATIONS, ids=IDS, indirect=True)
def test_sklearn_clone(stage: Stage):
    base = pytest.importorskip("sklearn.base", reason="scikit-learn is not installed")
    copy = base.clone(stage)
    assert copy is not stage and type(copy) is type(stage)
    assert copy.get_params() == stage.get_params()
    for name, value in stage.get_params().items():  # nothing shared that could be mutated
        if isinstance(value, (list, dict)):
            assert getattr(copy, name) is not value, name


@pytest.mark.parametrize("stage", IMPLEMENTATIONS, ids=IDS, indirect=True)
def test_set_params_refuses_an_unknown_name(stage: Stage):
    before = stage.get_params()
    first = type(stage).param_names()[0]
    with pytest.raises(
        ParameterError,
        match=rf"Unknown parameter\(s\) \['not_a_parameter'\] for "
        rf"{type(stage).__name__}: expected some of \['{first}'",
    ):
        stage.set_params(**{first: before[first], "not_a_parameter": 1})
    assert stage.get_params() == before  # nothing was set


@pytest.mark.parametrize("stage", IMPLEMENTATIONS, ids=IDS, indirect=True)
def test_wrong_typed_parameter_is_refused(stage: Stage, inputs: Inputs):
    cls = type(stage)
    impl = next(i for i in IMPLEMENTATIONS if i.cls is cls)
    key, constraints = next(iter(cls._parameter_constraints.items()))
    bad = wrong_typed(constraints)
    message = rf"The '{key}' parameter of {cls.__name__} must be .+\. Got {re.escape(repr(bad))} instead\."
    with pytest.raises(ParameterError, match=message):
        lfd.create(impl.slot, impl.name, **{**required_params(impl, inputs), key: bad})
    before = stage.get_params()
    with pytest.raises(ParameterError, match=message):
        stage.set_params(**{key: bad})
    assert stage.get_params() == before  # the earlier value is kept
    setattr(stage, key, bad)
    with pytest.raises(ParameterError, match=message):
        stage.validate_params()


# --------------------------------------------------------------------------- the contracts
def tiny_series(seed: int = 7, dims: int = 3) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    return [rng.normal(size=(n, dims)) for n in (9, 12, 7)]


def run_dtw(stage: Any, inputs: Inputs) -> None:
    from lfd.maths import dtw as reference

    series = tiny_series()
    D = stage.pairwise(series)
    assert D.shape == (3, 3, 3)
    np.testing.assert_allclose(D, D.transpose(1, 0, 2), atol=1e-12)
    np.testing.assert_array_equal(np.diagonal(D, axis1=0, axis2=1), 0.0)
    np.testing.assert_allclose(D, reference.pairwise_block(series, series, stage.cost), rtol=1e-9, atol=1e-9)
    block = stage.pairwise_block(series[:1], series[1:])
    np.testing.assert_allclose(block, D[:1, 1:], rtol=1e-9, atol=1e-12)
    a, b = series[0], series[1]
    p = stage.path(a, b)
    assert p.ndim == 2 and p.shape[1] == 2 and np.issubdtype(p.dtype, np.integer)
    assert reference.is_warping_path(p, len(a), len(b))
    assert reference.path_cost(a, b, p, stage.cost) == pytest.approx(reference.optimal_cost(a, b, stage.cost), rel=1e-9)


def run_compute(stage: Any, inputs: Inputs) -> None:
    dtw = lfd.create("dtw", "numba")
    series = tiny_series(seed=3)
    calls: list[tuple[int, int]] = []
    D = stage.pairwise(dtw, series, lambda done, total: calls.append((done, total)))
    np.testing.assert_allclose(D, dtw.pairwise(series), rtol=1e-12, atol=1e-12)
    assert not calls or calls[-1][0] == calls[-1][1]


def run_selector(stage: Any, inputs: Inputs) -> None:
    from lfd.learning.poses import prepare_poses

    recordings = inputs.synthetic
    dtw = lfd.create("dtw", "numba")
    series = prepare_poses([r.arms["left"].pose for r in recordings])
    times = [r.arms["left"].t - r.arms["left"].t[0] for r in recordings]
    sel = stage.select(series, times, dtw.pairwise(series), dtw)
    assert isinstance(sel, Selection)
    assert sel.distances.shape == (4, 4, 7) and sel.similarity.shape == (4,)
    assert 0 <= sel.reference < 4 and sel.partners and sel.reference not in sel.partners
    assert sel.aligned.shape == (len(sel.selected), len(sel.t), 7)
    assert not any(recordings[i].meta["outlier"] for i in sel.selected)  # the detour is never learned from


def run_gmm(stage: Any, inputs: Inputs) -> None:
    # the slot's data: [t, x, y, z, qx, qy, qz, qw] (gmm=riemannian needs the unit quaternion), in 3 clusters
    rng = np.random.default_rng(0)
    pos = np.concatenate([rng.normal(loc=centre, scale=0.3, size=(60, 4)) for centre in (0.0, 4.0, 8.0)])
    q = rng.normal([0.0, 0.0, 0.0, 1.0], 0.02, size=(180, 4))
    X = np.column_stack([pos, q / np.linalg.norm(q, axis=1, keepdims=True)])
    if "n_components" in stage.get_params():
        stage.set_params(n_components=3)
    assert stage.fit(X) is stage
    model = stage.model_
    k = model.n_components
    assert model.priors.shape == (k,) and model.means.shape == (k, 8) and model.covariances.shape == (k, 8, 8)
    assert model.priors.sum() == pytest.approx(1.0)
    np.testing.assert_allclose(model.covariances, model.covariances.transpose(0, 2, 1), atol=1e-12)
    assert np.isfinite(stage.log_likelihood_)
    if k == 3:
        np.testing.assert_allclose(np.sort(model.means[:, 0]), [0.0, 4.0, 8.0], atol=0.2)


def run_segmenter(stage: Any, inputs: Inputs) -> None:
    recordings, arms = inputs.assembly
    seg = stage.segment(recordings, arms)
    assert isinstance(seg, Segmentation)
    assert {a.arm for a in seg.actions} == {"left", "right"}
    assert {"grasp", "release"} <= {a.kind for a in seg.actions}
    assert set(seg.labels.values()) <= {o.name for o in inputs.cell_scene}
    assert {o.name for o in seg.objects} == set(seg.labels)


def run_perception(stage: Any, inputs: Inputs) -> None:
    truth = inputs.cell_scene
    seen = stage.perceive(inputs.tabletop if stage.needs_cloud else None, truth=truth)
    assert isinstance(seen, tuple) and seen and all(isinstance(o, ObjectObservation) for o in seen)
    assert [d["name"] for d in stage.detections_] == [o.name for o in seen]
    assert {"name", "position", "yaw_deg", "size"} <= set(stage.detections_[0])


def run_scene(stage: Any, inputs: Inputs) -> None:
    scene = stage.perceive(seed=3)
    assert isinstance(scene, tuple) and scene and all(isinstance(o, ObjectObservation) for o in scene)
    again = stage.perceive(seed=3)
    assert [o.name for o in again] == [o.name for o in scene]
    np.testing.assert_array_equal([o.pose for o in again], [o.pose for o in scene])


def run_executor(stage: Any, inputs: Inputs) -> None:
    task, scene = inputs.task, inputs.cell_scene
    for action in (stage.preview, stage.execute):
        report = action(task, scene)
        assert isinstance(report, ExecutionReport)
        assert report.checks and report.success == all(report.checks.values())
        assert report.success, (action.__name__, report.failed, report.details)  # the demonstrated scene
        if report.frames is not None:
            assert report.frames.ndim == 4 and report.frames.shape[-1] == 3 and report.frames.dtype == np.uint8


def run_source(stage: Any, inputs: Inputs) -> None:
    from lfd.checks import check_recordings
    from lfd.io.recordings import recordings_equal

    recordings = stage.load(seed=0, start=0)
    assert isinstance(recordings, list) and recordings and all(isinstance(r, Recording) for r in recordings)
    check_recordings(recordings)
    if not type(stage).live:  # stored data: the same recordings every time
        assert recordings_equal(recordings, stage.load(seed=0, start=0))
    else:
        assert len(recordings) == stage.n_teachers


CONTRACT_RUNS: dict[str, Callable[[Any, Inputs], None]] = {
    "source": run_source,
    "dtw": run_dtw,
    "compute": run_compute,
    "selector": run_selector,
    "gmm": run_gmm,
    "segmenter": run_segmenter,
    "perception": run_perception,
    "scene": run_scene,
    "executor": run_executor,
}


def test_every_slot_has_a_contract_run():
    assert set(CONTRACT_RUNS) == set(SLOTS)


#: lfd 0.1's names, kept until lfd 0.3.0: they keep the contract, and say that they are deprecated
DEPRECATED = {("scene", "file"): r"scene=file is deprecated .* use scene=files"}


@pytest.mark.parametrize("impl", _params(IMPLEMENTATIONS))
def test_contract_on_a_small_real_input(impl: Implementation, inputs: Inputs):
    stage = construct(impl, inputs)
    stage.set_params(**SMALL.get((impl.slot, impl.name), {}))
    deprecated = DEPRECATED.get((impl.slot, impl.name))
    try:
        with pytest.warns(DeprecationWarning, match=deprecated) if deprecated else contextlib.nullcontext():
            CONTRACT_RUNS[impl.slot](stage, inputs)
    except StageUnavailableError as exc:  # an optional dependency is missing
        pytest.skip(f"{impl.slot}={impl.name}: {exc}")
    finally:
        close = getattr(stage, "close", None)
        if callable(close):
            close()


# --------------------------------------------------------------------------- scikit-learn's habits
class _Blocks(lfd.stages.Compute):
    """A stage with a stage among its parameters (nested parameters: ``dtw__cost``)."""

    _parameter_constraints: ClassVar[dict[str, list[Any]]] = {"dtw": [object], "block_size": [Interval(int, 1, None)]}

    def __init__(self, dtw: Any = None, block_size: int = 8) -> None:
        self.dtw = dtw
        self.block_size = block_size

    def pairwise(self, dtw: Any, series: Any, progress: Any = None) -> np.ndarray:
        return dtw.pairwise(series)


def test_nested_parameters_expand_and_set_like_scikit_learn():
    outer = _Blocks(dtw=lfd.create("dtw", "numba"), block_size=4)
    assert outer.get_params(deep=False) == {"dtw": outer.dtw, "block_size": 4}
    assert outer.get_params() == {"dtw__cost": "squared", "dtw": outer.dtw, "block_size": 4}
    assert outer.set_params(dtw__cost="absolute", block_size=2) is outer
    assert outer.dtw.cost == "absolute" and outer.block_size == 2
    with pytest.raises(
        ParameterError,
        match=r"Unknown parameter\(s\) \['dtw__window'\] for _Blocks: expected some "
        r"of \['dtw__cost', 'dtw', 'block_size'\]",
    ):
        outer.set_params(dtw__window=3)
    with pytest.raises(
        ParameterError,
        match=r"The 'cost' parameter of NumbaDTW must be one of 'squared', "
        r"'absolute'\. Got 'cubic' instead\.",
    ):
        outer.set_params(block_size=5, dtw__cost="cubic")
    assert outer.block_size == 2 and outer.dtw.cost == "absolute"  # the earlier values are kept
    base = pytest.importorskip("sklearn.base", reason="scikit-learn is not installed")
    copy = base.clone(outer)
    assert copy.dtw is not outer.dtw and copy.get_params(deep=False)["block_size"] == 2
    assert copy.dtw.get_params() == outer.dtw.get_params()


def test_import_lfd_does_not_import_scikit_learn():
    import subprocess
    import sys

    code = (
        "import sys, lfd, lfd.stages, lfd.plugins; lfd.plugins.get_registry(); "
        "lfd.create('gmm', 'sklearn').get_params(); print('sklearn' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", out.stderr
