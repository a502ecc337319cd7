"""Auto-detection never guesses silently: it says what it detected and why, or refuses naming the options."""

from __future__ import annotations

import itertools
import logging

import numpy as np
import pytest
import scipy.io

from lfd.errors import DataError
from tests.plugins.lfd_files.helpers import load, poses

AMBIGUOUS = (
    r"holds an \(N, n, 7\) stack \(\d+, \d+, 7\) whose units cannot be told: .*lfd does not guess: say what the file "
    r"holds, with source.format=npy source.units=m\|cm\|mm source.quaternion=xyzw\|wxyz, or "
    r"source.format=robottasks9"
)
REACH = r"beyond 3 m, which no table-top arm reaches.*state them with source.units=cm or source.units=mm"


def stack(scale: float = 1.0, wxyz: bool = False, n_demos: int = 3, n: int = 30) -> np.ndarray:
    return np.stack([poses(n, seed, scale, wxyz) for seed in range(n_demos)])


# --- clean evidence: detected, with the reason ---------------------------------------------------


@pytest.mark.parametrize("scale", [0.05, 0.5, 1.0, 2.0, 5.0])  # largest coordinate 0.025 ... 2.5
def test_metres_stacks_are_generic_npy(tmp_path, scale):
    np.save(tmp_path / "m.npy", stack(scale))
    recs = load(tmp_path / "m.npy")
    assert [r.meta["format"] for r in recs] == ["npy"] * 3
    detected = recs[0].meta["detected"]
    assert detected["format"] == "npy" and detected["units"] == "m" and detected["quaternion"] == "xyzw"
    assert "whose coordinates all lie within 3 of the origin" in detected["why"] and "metres" in detected["why"]
    np.testing.assert_allclose(recs[1].arms["left"].pose, poses(30, 1, scale), atol=1e-12)


@pytest.mark.parametrize("scale", [8.0, 20.0, 100.0, 250.0, 400.0])  # every sample 3.2 ... 250 units away
def test_centimetre_stacks_are_robottasks9(tmp_path, scale):
    np.save(tmp_path / "cm.npy", stack(scale, wxyz=True))
    recs = load(tmp_path / "cm.npy")
    assert [r.meta["format"] for r in recs] == ["robottasks9"] * 3
    detected = recs[2].meta["detected"]
    assert detected == {
        "format": "robottasks9",
        "units": "cm",
        "quaternion": "wxyz",
        "why": detected["why"],
    }
    assert "with every sample" in detected["why"] and "centimetres" in detected["why"]
    assert "quaternion wxyz: the robottasks9 layout's order" in detected["why"] and "clock: 60 Hz" in detected["why"]
    np.testing.assert_allclose(recs[2].arms["left"].pose, poses(30, 2, scale / 100.0), atol=1e-12)


# --- ambiguous stacks: refused, never guessed -----------------------------------------------------

OUTLIERS = list(itertools.product([1, 3, 29], [3.01, 5.0, 40.0, -120.0, 1e4], [0, 1, 2]))  # count, value, axis


@pytest.mark.parametrize(("count", "value", "axis"), OUTLIERS)
def test_metres_stack_with_far_outliers_is_refused(tmp_path, count, value, axis):
    raw = stack(1.0)
    raw[1, :count, axis] = value  # the case: a metres recording with a few broken samples
    np.save(tmp_path / "outlier.npy", raw)
    with pytest.raises(DataError, match=rf"'.*outlier.npy' {AMBIGUOUS}"):
        load(tmp_path / "outlier.npy")
    # stating the layout decides it, and nothing is scaled behind the user's back
    recs = load(tmp_path / "outlier.npy", format="npy", units="m")
    assert recs[1].arms["left"].pose[0, axis] == value and recs[0].meta["detected"]["why"].startswith(
        "format npy: source.format=npy; units m: source.units=m"
    )


@pytest.mark.parametrize("scale", [700.0, 1000.0, 3000.0])  # millimetres: every sample beyond 300 units
def test_millimetre_stacks_are_refused(tmp_path, scale):
    np.save(tmp_path / "mm.npy", stack(scale))
    with pytest.raises(DataError, match=rf"{AMBIGUOUS}.*"):
        load(tmp_path / "mm.npy")
    recs = load(tmp_path / "mm.npy", format="npy", units="mm")
    np.testing.assert_allclose(recs[0].arms["left"].pose, poses(30, 0, scale / 1000.0), atol=1e-12)


@pytest.mark.parametrize("near", [(0.0, 0.0, 0.0), (1.0, 1.0, 1.0), (2.9, 0.0, 0.0)])
def test_centimetre_stack_with_samples_near_the_origin_is_refused(tmp_path, near):
    raw = stack(100.0, wxyz=True)
    raw[0, 5, :3] = near
    np.save(tmp_path / "mixed.npy", raw)
    with pytest.raises(DataError, match=r"1 of 90 samples lie within 3 units of the origin \(metres\?\)"):
        load(tmp_path / "mixed.npy")
    assert len(load(tmp_path / "mixed.npy", format="robottasks9")) == 3


def test_non_finite_samples_do_not_decide_the_units(tmp_path):
    raw = stack(100.0, wxyz=True)
    raw[1, 7, :3] = np.nan
    np.save(tmp_path / "gap.npy", raw)
    with pytest.raises(DataError, match=r"Recording 'gap.npy#1', arm 'left', has a non-finite value .* at sample 7"):
        load(tmp_path / "gap.npy")


# --- the layout's units, checked against the reach of an arm -------------------------------------


@pytest.mark.parametrize("scale", [10.0, 100.0, 1000.0])
def test_one_recording_npy_beyond_reach_is_refused(tmp_path, scale):
    np.save(tmp_path / "one.npy", poses(20, scale=scale))
    with pytest.raises(DataError, match=rf"'.*one.npy' \(npy\), recording 'one.npy': a position reaches .* {REACH}"):
        load(tmp_path / "one.npy")
    pose = load(tmp_path / "one.npy", units="mm" if scale == 1000.0 else "cm")[0].arms["left"].pose
    np.testing.assert_allclose(pose[:, :3], poses(20)[:, :3] * scale * (0.001 if scale == 1000.0 else 0.01))


@pytest.mark.parametrize("scale", [10.0, 1000.0])
def test_csv_in_other_units_is_refused(write_csv, pose_rows, scale):
    rows = pose_rows(10)
    rows[:, 1:4] *= scale
    path = write_csv("mm.csv", ["t", "x", "y", "z", "qx", "qy", "qz", "qw"], rows)
    with pytest.raises(DataError, match=rf"'.*mm.csv' \(csv\), recording 'mm.csv': a position reaches .* {REACH}"):
        load(path)
    assert load(path, units="mm")[0].meta["detected"]["units"] == "mm"


def test_tud_archive_in_centimetres_is_refused(tmp_path):
    base = poses(12, wxyz=True)
    np.savez(tmp_path / "last.npz", training_traj=base[:, :3] * 100.0, training_ori=base[:, 3:])
    with pytest.raises(DataError, match=rf"\(tud_franka\), recording 'last.npz': a position reaches 50.\d+ m.*{REACH}"):
        load(tmp_path / "last.npz")


def test_mat_in_centimetres_is_refused(tmp_path):
    demos = np.zeros((1, 1), dtype=[("Data0", object)])
    demos[0, 0]["Data0"] = np.vstack([0.1 * np.arange(1, 11), poses(10, scale=100.0, wxyz=True).T])
    scipy.io.savemat(tmp_path / "valve.mat", {"s": demos})
    with pytest.raises(DataError, match=rf"\(baxter_valve\), recording 'valve.mat#0': a position reaches .*{REACH}"):
        load(tmp_path / "valve.mat")


def test_explicit_metres_are_taken_as_stated(tmp_path):
    np.save(tmp_path / "hall.npy", poses(20, scale=10.0))  # a mobile manipulator in a 5 m hall
    pose = load(tmp_path / "hall.npy", units="m")[0].arms["left"].pose
    np.testing.assert_allclose(pose[:, :3], poses(20, scale=10.0)[:, :3])


# --- what was detected is said: meta and the lfd.files logger -----------------------------------


def test_each_file_is_logged_once_with_its_reason(tmp_path, caplog):
    np.save(tmp_path / "a.npy", stack(1.0))
    np.save(tmp_path / "b.npy", stack(100.0, wxyz=True))
    np.savez(tmp_path / "c.npz", x=poses(10), y=poses(10, 1))
    with caplog.at_level(logging.INFO, logger="lfd.files"):
        recs = load(tmp_path)
    records = [r for r in caplog.records if r.name == "lfd.files"]
    assert [r.levelno for r in records] == [logging.INFO] * 3
    assert [r.getMessage().split(":")[0] for r in records] == [str(tmp_path / n) for n in ("a.npy", "b.npy", "c.npz")]
    assert "metres, the generic npy layout" in records[0].getMessage()
    assert "the RoboTasks9 layout" in records[1].getMessage()
    assert ".npz archive without training_traj: generic arrays (npy)" in records[2].getMessage()
    assert records[1].getMessage().endswith(recs[3].meta["detected"]["why"])


def test_explicit_options_are_the_reason(tmp_path):
    np.save(tmp_path / "task.npy", stack(100.0, wxyz=True))
    (rec, *_) = load(tmp_path / "task.npy", format="npy", units="cm", quaternion="wxyz", rate_hz=50.0)
    assert rec.meta["detected"] == {
        "format": "npy",
        "units": "cm",
        "quaternion": "wxyz",
        "why": "format npy: source.format=npy; units cm: source.units=cm; quaternion wxyz: source.quaternion=wxyz; "
        "clock: 50 Hz, source.rate_hz",
    }


def test_columns_option_is_the_quaternion_reason(tmp_path):
    np.save(tmp_path / "w.npy", poses(10, wxyz=True))
    (rec,) = load(tmp_path / "w.npy", columns=["x", "y", "z", "qw", "qx", "qy", "qz"])
    assert rec.meta["detected"]["quaternion"] == "wxyz"
    assert "quaternion wxyz: as named by source.columns" in rec.meta["detected"]["why"]
    np.testing.assert_allclose(rec.arms["left"].pose, poses(10), atol=1e-12)
