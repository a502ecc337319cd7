"""The README's Python API block, run as written: a notebook user's first cell, in a folder with ``demos/``.

The block is the first ``python`` code block after the heading ``## Python API``. It runs in a
fresh folder that holds ``demos/``: five CSV demonstrations and the ``objects.json`` the camera saw
(:func:`tests.api.conftest.write_demos`), as a user's notebook folder would.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from tests.api.conftest import write_demos
from tests.conftest import REPO


def readme_api_block() -> str:
    text = (REPO / "README.md").read_text(encoding="utf-8")
    section = text.split("\n## Python API", 1)[1]
    found = re.search(r"```python\n(.*?)```", section, re.S)
    assert found, "README.md: no ```python block under '## Python API'"
    return found.group(1)


def test_the_block_is_the_notebook_way_in():
    block = readme_api_block()
    assert "lfd.learn(" in block and "lfd.reproduce(" in block and ".reproduce(start=" in block
    assert "scene = " in block.split("lfd.reproduce(")[0]  # every name it uses is defined in it


@pytest.mark.slow  # learns, renders the paper's figures (about 10 s on 2 shared cores)
def test_the_readme_python_api_block_runs_as_written(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    write_demos(tmp_path / "demos")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the conditioning's note: 5 demonstrations, its fallback
        exec(compile(readme_api_block(), "README.md (Python API)", "exec"), namespace)
    assert str(namespace["result"]) == "LearnResult(5 recordings; left: 5 of 5 selected)"
    assert namespace["pose"].shape == (400, 7) and namespace["path"].shape == (400, 7)
    assert all(Path(f).is_file() for f in namespace["files"]) and (tmp_path / "figures").is_dir()
    reproduction = namespace["reproduction"]
    assert reproduction.pose["left"].shape == (400, 7) and np.any(reproduction.gripper["left"])
