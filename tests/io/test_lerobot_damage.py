"""A damaged LeRobot dataset is refused with a message that names it, never a raw error."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from lfd.errors import DataError
from lfd.io.lerobot import read_dataset, write_dataset

pytest.importorskip("pyarrow")


@pytest.fixture
def dataset(tmp_path: Path, synth) -> Path:
    return write_dataset([synth.recording(seed=s) for s in (1, 2)], tmp_path / "ds", task="assembly")


def _edit_info(root: Path, edit) -> None:
    path = root / "meta" / "info.json"
    info = json.loads(path.read_text())
    path.write_text(json.dumps(edit(info)))


@pytest.mark.parametrize(
    ("damage", "match"),
    [
        (
            lambda r: (r / "meta" / "info.json").write_text("[1, 2]"),
            r"info '.*info.json' is damaged: expected a JSON obj",
        ),
        (lambda r: (r / "meta" / "info.json").write_text("[" * 5000 + "]" * 5000), r"info.json' is refused: .*deep"),
        (lambda r: (r / "meta" / "info.json").write_text("{not json"), r"info.json' is not valid JSON"),
        (lambda r: _edit_info(r, lambda i: {**i, "features": 3}), r"expected a JSON object with a 'features' object"),
        (
            lambda r: _edit_info(r, lambda i: {**i, "features": {**i["features"], "observation.state": []}}),
            r"LeRobot dataset '.*ds' has no observation.state feature: expected the robot's state",
        ),
        (lambda r: (r / "meta" / "lfd.json").write_text('{"episodes": 7}'), r"LeRobot dataset '.*ds' is damaged: "),
        (lambda r: (r / "meta" / "lfd.json").write_text("{" * 3000), r"lfd metadata '.*lfd.json' is"),
        (
            lambda r: (r / "data" / "chunk-000" / "file-000.parquet").write_bytes(b"PAR1 not a parquet file PAR1"),
            r"LeRobot dataset '.*ds' has a data file pyarrow cannot read: ",
        ),
    ],
)
def test_a_damaged_dataset_is_refused_naming_it(dataset, damage, match):
    damage(dataset)
    with pytest.raises(DataError, match=match):
        read_dataset(dataset)
