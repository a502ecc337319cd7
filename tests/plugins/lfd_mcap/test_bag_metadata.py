"""A bag folder's metadata.yaml as a hostile user writes it: bounded to read, and its files kept inside the folder.

- read through :mod:`lfd.io.bounded`: an alias bomb, a 20 MB file, text that is not UTF-8,
  a 5,000-digit integer and 100,000-deep nesting are refused, naming the file;
- the files it lists (``relative_file_paths``, ``files[].path``) may not leave the folder:
  ``../``, absolute paths and symbolic links out are refused, naming the path and never
  quoting a byte of the file it points to.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

import lfd
from lfd.errors import DataError
from lfd_mcap.bags import METADATA_MAX_BYTES
from tests.conftest import REPO
from tests.io.test_bounded import billion_laughs
from tests.plugins.lfd_mcap.rosbag import DEMO_SOURCE, Messages, demonstration, write_bag

pytest.importorskip("rosbags", reason="the rosbags package (the test extra) writes the bags")

FOREIGN = b"root:x:0:0:root:/root:/bin/bash\nSECRET-FOREIGN-CONTENT\n"


@pytest.fixture(scope="module")
def bag_folder(tmp_path_factory, synth) -> Path:
    m = Messages()
    return write_bag(tmp_path_factory.mktemp("bags") / "demo", demonstration(synth.recording(seed=3), m), m)


@pytest.fixture
def bag(tmp_path, bag_folder) -> Path:
    """A fresh copy of the bag folder (its metadata.yaml to be edited), with a foreign file beside it."""
    import shutil

    copy = tmp_path / "bags" / "demo"
    shutil.copytree(bag_folder, copy)
    (tmp_path / "bags" / "outside.mcap").write_bytes(FOREIGN)
    return copy


def quotes_foreign_bytes(text: str) -> bool:
    """Whether ``text`` holds the foreign file's bytes (as text, or as mcap's tuple of its first eight)."""
    return "root:x" in text or "SECRET" in text or "(114, 111, 111, 116" in text


def load(path: Path) -> list:
    return lfd.create("source", "mcap", path=str(path), **DEMO_SOURCE).load()


def edit(bag: Path, **info) -> None:
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())
    meta["rosbag2_bagfile_information"].update(info)
    (bag / "metadata.yaml").write_text(yaml.safe_dump(meta))


def test_the_untouched_bag_is_read(bag):
    (rec,) = load(bag)
    assert rec.name == "demo"


@pytest.mark.parametrize(
    ("text", "pattern"),
    [
        (billion_laughs() + "rosbag2_bagfile_information: {relative_file_paths: *i}\n", r"stands for more than"),
        ("rosbag2_bagfile_information: {relative_file_paths: [caf\xe9.mcap]}\n", r"is not UTF-8 text"),
        ("rosbag2_bagfile_information: {version: " + "9" * 5000 + "}\n", r"integer of 5000 digits"),
        ("rosbag2_bagfile_information: " + "[" * 100_000 + "]" * 100_000, r"nests deeper than 100 levels"),
        ("rosbag2_bagfile_information: [unclosed\n", r"is not valid YAML: .*line 2"),
        ("just text\n", r"expected the mapping rosbag2_bagfile_information .* received a str"),
    ],
    ids=["alias bomb", "latin-1", "5000 digits", "100000 deep", "not YAML", "not a mapping"],
)
def test_a_hostile_metadata_yaml_is_refused_naming_it(bag, text, pattern):
    (bag / "metadata.yaml").write_bytes(text.encode("latin-1") if "caf" in text else text.encode())
    with pytest.raises(DataError, match=r"'.*demo(/metadata\.yaml)?'.*" + pattern):
        load(bag)


def test_a_20_mb_metadata_yaml_is_refused_by_its_size(bag):
    with open(bag / "metadata.yaml", "a") as f:
        f.write("# padding\n" * 2_000_000)
    with pytest.raises(
        DataError,
        match=rf"Bag metadata file '.*demo/metadata\.yaml' is too large: expected at most {METADATA_MAX_BYTES} "
        r"bytes \(METADATA_MAX_BYTES\)",
    ):
        load(bag)


@pytest.mark.parametrize(
    ("listed", "why"),
    [
        ("../outside.mcap", r"a path through '\.\.'"),
        ("sub/../../outside.mcap", r"a path through '\.\.'"),
        ("ABSOLUTE", r"an absolute path"),
        ("link.mcap", r"a symbolic link to a file outside it"),
        ("loop.mcap", r"a symbolic link that cannot be resolved"),
    ],
)
@pytest.mark.parametrize("key", ["relative_file_paths", "files"])
def test_a_listed_file_outside_the_folder_is_refused_and_never_read(bag, listed, why, key):
    outside = bag.parent / "outside.mcap"
    (bag / "link.mcap").symlink_to(outside)
    (bag / "loop.mcap").symlink_to(bag / "loop.mcap")
    name = str(outside) if listed == "ABSOLUTE" else listed
    edit(bag, **({key: [name]} if key == "relative_file_paths" else {"relative_file_paths": [], key: [{"path": name}]}))
    with pytest.raises(
        DataError, match=rf"metadata\.yaml lists '.*', which is outside the folder \({why}\): expected the bag's own"
    ) as info:
        load(bag)
    assert not quotes_foreign_bytes(str(info.value))


def test_a_listed_symlink_inside_the_folder_is_followed(bag):
    (bag / "sub").mkdir()
    (bag / "demo.mcap").rename(bag / "sub" / "demo.mcap")
    (bag / "demo.mcap").symlink_to(Path("sub") / "demo.mcap")
    assert load(bag)[0].name == "demo"


def test_a_file_that_is_not_mcap_is_named_but_none_of_its_bytes_is_quoted(tmp_path):
    path = tmp_path / "passwd.mcap"
    path.write_bytes(FOREIGN)
    with pytest.raises(DataError, match=r"'.*passwd\.mcap' is truncated or corrupt: .*not an MCAP file") as info:
        load(path)
    assert not quotes_foreign_bytes(str(info.value))


def run_learn(bag: Path, tmp_path: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "LFD_HOME": str(tmp_path / "home")}
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "lfd",
            "stage=learn",
            "source=mcap",
            f"source.path={bag}",
            "figures=false",
            f"hydra.run.dir={tmp_path / 'run'}",
        ],
        capture_output=True,
        text=True,
        timeout=300,  # the guard: the bomb once hung this command
        cwd=REPO,
        env=env,
        stdin=subprocess.DEVNULL,
    )


def test_stage_learn_refuses_an_alias_bomb_in_metadata_yaml_with_status_2(bag, tmp_path):
    (bag / "metadata.yaml").write_text(billion_laughs() + "rosbag2_bagfile_information: {relative_file_paths: *i}\n")
    proc = run_learn(bag, tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "metadata.yaml' is refused: it stands for more than 100000 nodes (MAX_NODES)" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_stage_learn_refuses_a_listed_file_outside_the_folder_without_quoting_it(bag, tmp_path):
    edit(bag, relative_file_paths=["../../../../../../../../etc/passwd"])
    proc = run_learn(bag, tmp_path)
    assert proc.returncode == 2, proc.stderr[-2000:]
    assert "which is outside the folder (a path through '..')" in proc.stderr
    assert not quotes_foreign_bytes(proc.stderr) and "Traceback" not in proc.stderr
