"""Registration of the two sources, cheap import, and their Hydra config options."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest
from omegaconf import OmegaConf

import lfd
from lfd.app.run import Run
from lfd.app.summary import RunSummary
from lfd.stages import Source
from tests.conftest import REPO

HEAVY = ("scipy", "numba", "sklearn", "pybullet", "dtaidistance", "tslearn", "dask", "mcap_ros2", "pandas")


@pytest.mark.parametrize("name", ["files", "synthetic"])
def test_registered_as_stored_sources(name):
    assert name in lfd.available("source")
    from lfd.plugins import get_registry

    impl = get_registry().get("source", name)
    assert issubclass(impl.cls, Source) and impl.cls.live is False and impl.plugin == "lfd_files"


def test_import_and_registration_stay_cheap():
    code = (
        "import sys, lfd_files\n"
        "from lfd.plugins import Registry\n"
        "lfd_files.lfd_register(registry=Registry())\n"
        f"print([m for m in {HEAVY!r} if m in sys.modules])\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=REPO)
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize("name", ["files", "synthetic"])
def test_yaml_holds_every_constructor_keyword_with_its_default(name):
    from lfd.plugins import get_registry

    cls = get_registry().get("source", name).cls
    node = OmegaConf.load(REPO / "conf" / "source" / f"{name}.yaml")
    assert node.name == name
    assert set(node) - {"name"} == set(cls.param_names())
    defaults = {k: p.default for k, p in inspect.signature(cls.__init__).parameters.items() if k != "self"}
    for key in cls.param_names():
        raw = OmegaConf.to_container(node, resolve=False)[key]
        if key == "path":
            assert raw == "???" and defaults[key] is inspect.Parameter.empty
        elif key == "seed":
            assert raw == "${seed}"
        elif key == "arms":
            assert raw == list(defaults[key]) == ["left"]
        else:
            assert raw == defaults[key], key


def _run(cfg, tmp_path) -> Run:
    """A run of ``cfg`` that builds stages only (no observers, nothing written)."""
    return Run(
        cfg,
        tmp_path / "run",
        None,
        RunSummary(stage="learn", paths={}),
        tmp_path / "recordings",
        tmp_path / "library.sqlite",
    )


def test_compose_and_build_both_options(tmp_path, pose_rows, write_csv):
    """Our two YAMLs composed under a minimal primary config (the full one is the app's to test)."""
    import shutil

    from hydra import compose, initialize_config_dir

    conf = tmp_path / "conf"
    (conf / "source").mkdir(parents=True)
    for name in ("files", "synthetic"):
        shutil.copy(REPO / "conf" / "source" / f"{name}.yaml", conf / "source")
    (conf / "config.yaml").write_text("defaults:\n  - source: synthetic\n  - _self_\nseed: 0\n")
    data = tmp_path / "data"
    write_csv("data/a.csv", ["t", "x", "y", "z", "qx", "qy", "qz", "qw"], pose_rows(10))
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        files_cfg = compose("config", overrides=["source=files", f"source.path={data}", "source.units=cm"])
        synth_cfg = compose("config", overrides=["seed=5", "source.n_recordings=3"])
    files = _run(files_cfg, tmp_path).build("source")
    assert files.units == "cm" and len(files.load()) == 1
    synth = _run(synth_cfg, tmp_path).build("source")
    assert synth.seed == 5 and [r.name for r in synth.load()] == ["synthetic-0", "synthetic-1", "synthetic-2"]


def test_files_source_needs_a_path(tmp_path):
    from lfd.errors import ParameterError

    with pytest.raises(ParameterError, match=r"Cannot build source=files \(FilesSource\).*path"):
        lfd.create("source", "files")
