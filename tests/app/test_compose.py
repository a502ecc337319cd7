"""Every shipped config option composes with Hydra's compose API and builds its stages.

The options are discovered, not listed: every YAML file of every config group in
the installed ``lfd.conf`` package, plus the ConfigStore options that
:func:`lfd.app.config.register_configs` generates for plugins without a YAML
(the third-party ``dtw=banded``). Required values (``???``) are filled with a small
real path made in a temporary folder.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import fields
from importlib import resources
from pathlib import Path
from typing import Any, get_args

import numpy as np
import pytest
from hydra import compose, initialize_config_module
from hydra.core.config_store import ConfigStore
from hydra.errors import ConfigCompositionException, MissingConfigException
from omegaconf import DictConfig, OmegaConf

import lfd
from lfd.app.config import options_schema, register_configs, shipped_options, stage_params
from lfd.app.console.confirm import ConfirmMode
from lfd.plugins import get_registry
from lfd.stages import CONTRACTS, SLOTS

register_configs()


def _groups() -> dict[str, list[str]]:
    """Config group -> its YAML options, from the installed ``lfd.conf`` package folder."""
    root = resources.files("lfd.conf")
    out = {}
    for folder in root.iterdir():
        if folder.is_dir() and not folder.name.startswith(("_", ".")):
            names = sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".yaml"))
            if names:
                out[folder.name] = names
    return out


def _stored_only() -> dict[str, list[str]]:
    """Slot -> the ConfigStore options of plugins that ship no YAML (register_configs)."""
    store = ConfigStore.instance()
    out = {}
    for slot in SLOTS:
        try:
            names = store.list(slot)
        except OSError:  # nothing stored for this slot
            continue
        extra = sorted(n[:-5] for n in names if n.endswith(".yaml") and n[:-5] not in shipped_options(slot))
        if extra:
            out[slot] = extra
    return out


GROUPS = _groups()
STORED = _stored_only()
OPTIONS = sorted(
    {(g, o) for g, names in GROUPS.items() for o in names} | {(g, o) for g, names in STORED.items() for o in names}
)


@contextmanager
def hydra_context() -> Iterator[None]:
    with initialize_config_module(config_module="lfd.conf", version_base="1.3"):
        yield


@pytest.fixture(scope="module")
def small_paths(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A real CSV recording (for source.path) and a real JSON scene (for scene.path)."""
    folder = tmp_path_factory.mktemp("compose")
    rng = np.random.default_rng(0)
    t = np.arange(30) * 0.01
    pos = np.column_stack([0.4 + 0.1 * np.sin(t), 0.1 * np.cos(t), 0.3 - 0.05 * t]) + rng.normal(0, 1e-4, (30, 3))
    rows = np.column_stack([t, pos, np.tile([0.0, 0.0, 0.0, 1.0], (30, 1))])
    csv = folder / "demo.csv"
    csv.write_text("t,x,y,z,qx,qy,qz,qw\n" + "\n".join(",".join(f"{v:.9g}" for v in r) for r in rows) + "\n")
    scene = folder / "scene.json"
    scene.write_text(
        json.dumps({"objects": [{"name": "A", "pose": [0.65, 0.3, 0.78, 0, 0, 0, 1], "size": [0.06, 0.06, 0.06]}]})
    )
    return {"source": csv, "scene": scene, "root": folder / "store"}


def compose_filled(overrides: list[str], paths: dict[str, Path]) -> DictConfig:
    """Compose ``config`` with ``overrides``; every required ``<slot>.path`` gets a small real file."""
    base = [*overrides, f"paths.root={paths['root']}"]
    cfg = compose(config_name="config", overrides=base)
    fill = []
    for slot in SLOTS:
        for key in cfg[slot]:
            if OmegaConf.is_missing(cfg[slot], key):
                assert key == "path" and slot in paths, f"no small real value known for {slot}.{key}=???"
                fill.append(f"{slot}.{key}={paths[slot]}")
    return compose(config_name="config", overrides=base + fill) if fill else cfg


def build_all(cfg: DictConfig) -> dict[str, Any]:
    """Every slot's stage object from the composed config, as Run.build makes them."""
    registry = get_registry()
    stages = {}
    for slot in SLOTS:
        name, params = stage_params(cfg[slot])
        params.pop("confirm", None)  # executor.confirm: lfd 0.1's place of the top-level confirm (Run.build)
        stage = lfd.create(slot, name, **params)
        assert type(stage) is registry.get(slot, name).cls and isinstance(stage, CONTRACTS[slot])
        assert stage.get_params() == params
        stages[slot] = stage
    return stages


def test_discovery_finds_every_slot_and_the_generated_options():
    assert set(SLOTS) <= set(GROUPS), "every slot is a config group folder of lfd.conf"
    assert "confirm" in GROUPS
    registry = get_registry()
    for slot in SLOTS:  # every registered implementation is an option: a YAML or a generated node
        assert set(registry.names(slot)) <= set(GROUPS[slot]) | set(STORED.get(slot, [])), slot


@pytest.mark.parametrize(("group", "option"), OPTIONS, ids=[f"{g}={o}" for g, o in OPTIONS])
def test_every_option_composes_and_builds(group: str, option: str, small_paths: dict[str, Path]):
    with hydra_context():
        cfg = compose_filled([f"{group}={option}"], small_paths)
    assert OmegaConf.missing_keys(cfg) == set()
    if group == "confirm":
        assert cfg.confirm.mode == ConfirmMode(option)
    elif group == "live":  # an observer of the run, not a stage (lfd.app.runlog.live)
        assert cfg.live.name == option
    else:
        impl = get_registry().get(group, cfg[group].name)
        keys = set(cfg[group]) - {"name", "confirm"}
        assert keys == set(impl.cls.param_names()), "the option's keys are exactly the constructor's arguments"
    build_all(cfg)


@pytest.mark.parametrize("option", GROUPS.get("confirm", []))
def test_confirm_options_decide_the_green_light(option: str, small_paths: dict[str, Path]):
    from lfd.app.console.confirm import confirm_choice

    with hydra_context():
        cfg = compose_filled([f"confirm={option}"], small_paths)
    assert confirm_choice(cfg) == option
    assert cfg.executor.get("confirm") is None


def test_lfd_0_1_s_executor_confirm_still_decides_and_warns(small_paths: dict[str, Path]):
    from lfd.app.console.confirm import confirm_choice

    with hydra_context():
        cfg = compose_filled(["executor.confirm=no"], small_paths)
    with pytest.warns(
        DeprecationWarning,
        match=r"executor\.confirm=no is deprecated since lfd 0\.2\.0 and will be removed in lfd 0\.3\.0: "
        r"use the top-level confirm=no",
    ):
        assert confirm_choice(cfg) == "no"


def test_wrong_confirm_value_is_refused_listing_the_choices(small_paths: dict[str, Path]):
    with hydra_context(), pytest.raises(ConfigCompositionException, match=r"confirm\.mode") as info:
        compose_filled(["confirm.mode=maybe"], small_paths)
    assert re.search(
        r"Invalid value 'maybe', expected one of \[auto, ask, console, yes, no\]", str(info.value.__cause__)
    )


def _numeric_parameters() -> list[tuple[str, str, str]]:
    """``(slot, option, key)`` for the int/float parameters of the options generated for plugins without YAML."""
    out = []
    registry = get_registry()
    for slot, names in STORED.items():
        for name in names:
            for f in fields(options_schema(slot, name, registry.get(slot, name).cls)):
                if {int, float} & ({f.type} | set(get_args(f.type))):  # int, float, Optional[int], ...
                    out.append((slot, name, f.name))
    return out


NUMERIC = _numeric_parameters()


@pytest.mark.parametrize(("slot", "option", "key"), NUMERIC, ids=[f"{s}={o}.{k}" for s, o, k in NUMERIC])
def test_generated_option_refuses_a_wrong_type_at_compose_time(
    slot: str, option: str, key: str, small_paths: dict[str, Path]
):
    with (
        hydra_context(),
        pytest.raises(ConfigCompositionException, match=rf"Error merging override {slot}.{key}=abc") as info,
    ):
        compose_filled([f"{slot}={option}", f"{slot}.{key}=abc"], small_paths)
    assert re.search(
        rf"Value 'abc' of type 'str' could not be converted to (Integer|Float)\s+full_key: {slot}.{key}",
        str(info.value.__cause__),
    )


def test_the_third_party_option_is_among_the_generated_ones():
    if ("dtw", "banded") not in {(i.slot, i.name) for i in get_registry().implementations()}:
        pytest.skip("the third-party example plugin (pip install ./plugins/third_party_example) is not installed")
    assert "banded" in STORED.get("dtw", []) and ("dtw", "banded", "window") in NUMERIC


def test_a_wrong_parameter_value_is_refused_when_the_stage_is_built(small_paths: dict[str, Path]):
    with hydra_context():
        cfg = compose_filled(["gmm.n_components=0"], small_paths)
    with pytest.raises(
        lfd.errors.ParameterError,
        match=r"The 'n_components' parameter of NumpyGMM must be an int in \[1, inf\), the str 'bic' or the str "
        r"'auto'\. Got 0 instead\.",
    ):
        build_all(cfg)


@pytest.mark.parametrize("group", [g for g in SLOTS if g in GROUPS])
def test_an_unknown_option_is_refused_listing_the_available_ones(group: str, small_paths: dict[str, Path]):
    with hydra_context(), pytest.raises(MissingConfigException, match=rf"Could not find '{group}/nope'") as info:
        compose_filled([f"{group}=nope"], small_paths)
    listed = re.search(rf"Available options in '{group}':\n((?:\t.+\n)+)", str(info.value))
    assert listed, str(info.value)
    available = set(listed.group(1).split())
    assert available == set(GROUPS[group]) | set(STORED.get(group, []))
