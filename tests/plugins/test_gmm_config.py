"""conf/gmm/*.yaml: one file per backend, every constructor keyword with its default."""

from __future__ import annotations

from pathlib import Path

import pytest
from omegaconf import OmegaConf

import lfd
from lfd.plugins import get_registry

CONF = Path(__file__).resolve().parents[2] / "conf" / "gmm"


@pytest.mark.parametrize("name", ["numpy", "sklearn", "riemannian"])
def test_yaml_lists_every_parameter_with_its_default(name):
    raw = OmegaConf.load(CONF / f"{name}.yaml")
    assert raw.name == name
    assert OmegaConf.to_container(raw)["random_state"] == "${seed}"
    cfg = OmegaConf.to_container(OmegaConf.merge({"seed": 7}, {"gmm": raw}), resolve=True)["gmm"]
    cls = get_registry().get("gmm", name).cls
    params = {k: v for k, v in cfg.items() if k != "name"}
    assert sorted(params) == sorted(cls.param_names())
    defaults = cls.default_params()
    for key, value in params.items():
        expected = 7 if key == "random_state" else defaults[key]
        assert value == (list(expected) if isinstance(expected, tuple) else expected), key
    gmm = lfd.create("gmm", name, **params)
    assert gmm.random_state == 7
