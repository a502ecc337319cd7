"""Units in CSV column names, lfd's CSV export read back by source=files, and renormalisation counted only when real."""

from __future__ import annotations

import logging

import numpy as np
import pytest

import lfd
from lfd.checks import counting_repairs
from lfd.errors import DataError
from lfd.io.export_files import COLUMNS, UNITS, trajectory_table, write_files


def load(path, **params):
    return lfd.create("source", "files", path=str(path), **params).load()


def test_the_export_names_every_column_with_its_unit():
    assert COLUMNS[:9] == ["t_s", "x_m", "y_m", "z_m", "qx", "qy", "qz", "qw", "gripper"]
    assert {"cov_x_x_m2", "cov_x_qw_m", "cov_qw_z_m", "cov_qx_qy"} <= set(COLUMNS) and len(COLUMNS) == 58
    assert UNITS["t_s"] == "s" and UNITS["x_m"] == "m" and UNITS["cov_y_z_m2"] == "m^2" and UNITS["cov_x_qx_m"] == "m"
    assert UNITS["qw"] == UNITS["cov_qx_qy"] == "1"


def test_lfds_csv_export_is_read_back_by_lfds_csv_reader(tmp_path, assembly, caplog):
    write_files(assembly, tmp_path)
    for arm in ("left", "right"):
        table = trajectory_table(assembly, arm)
        with caplog.at_level(logging.INFO, logger="lfd"), counting_repairs() as counts:
            (rec,) = load(tmp_path / f"assembly_v0_{arm}.csv", arm=arm)
        stream = rec.arms[arm]
        assert list(rec.arms) == [arm] and rec.meta["detected"]["units"] == "m"
        assert "units m: the column names (x_m, ...)" in rec.meta["detected"]["why"]
        np.testing.assert_allclose(stream.t, table[:, 0], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(stream.pose, table[:, 1:8], rtol=0, atol=5e-10)  # %.10g
        assert stream.gripper.tolist() == (table[:, 8] == 1.0).tolist()
        assert counts["quaternions_renormalised"] == 0  # unit to 1e-10: rounding, not a repair
        assert "renormalised" not in caplog.text
    both = load(tmp_path, pattern="*.csv")  # the export folder: its npy tables have no column names
    assert [r.name for r in both] == ["assembly_v0_left.csv", "assembly_v0_right.csv"]


def test_units_in_the_names_are_taken_and_must_agree(tmp_path):
    rows = np.array([[0.1 * k, 100.0 + k, 200.0, 300.0, 0, 0, 0, 1] for k in range(6)])
    path = tmp_path / "demo.csv"
    np.savetxt(path, rows, delimiter=",", header="t_s,x_mm,y_mm,z_mm,qx,qy,qz,qw", comments="")
    (rec,) = load(path)
    np.testing.assert_allclose(rec.arms["left"].pose[:, :3], rows[:, 1:4] / 1000.0)
    assert rec.meta["detected"]["units"] == "mm"
    assert load(path, units="mm")[0].meta["detected"]["units"] == "mm"
    with pytest.raises(DataError, match=r"names its positions in mm \(the columns \['x_mm', 'y_mm', 'z_mm'\]\), but "):
        load(path, units="m")
    np.savetxt(path, rows, delimiter=",", header="t_s,x_mm,y_m,z_mm,qx,qy,qz,qw", comments="")
    with pytest.raises(DataError, match=r"names its positions in several units \['m', 'mm'\] .*e\.g\. x_m, y_m, z_m"):
        load(path)


def test_a_renormalisation_is_counted_only_where_the_norm_was_off(tmp_path):
    q = np.tile([0.0, 0.0, 0.0, 1.0], (20, 1))
    q[2] *= 1 + 1e-9  # rounding: normalised, not reported
    q[5] *= 1 + 1e-3  # off: a repair
    q[7] *= 1 - 2e-5
    rows = np.column_stack([np.arange(20) / 10.0, np.zeros((20, 3)), q])
    path = tmp_path / "demo.csv"
    np.savetxt(path, rows, delimiter=",", header="t,x,y,z,qx,qy,qz,qw", comments="", fmt="%.17g")
    with counting_repairs() as counts:
        (rec,) = load(path)
    assert counts["quaternions_renormalised"] == 2
    np.testing.assert_allclose(np.linalg.norm(rec.arms["left"].pose[:, 3:], axis=1), 1.0, atol=1e-15)
