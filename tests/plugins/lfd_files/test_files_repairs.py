"""The files source reports the quaternion repairs it makes (sign continuity, renormalisation)."""

from __future__ import annotations

import logging

import numpy as np

import lfd
from lfd.checks import counting_repairs


def test_sign_flips_and_renormalisation_are_counted_and_logged(tmp_path, caplog):
    t = np.arange(20) / 10.0
    q = np.tile([0.0, 0.0, 0.0, 1.0], (20, 1))
    q[10:] *= -1.0  # the recorder switched to -q halfway: the same rotation
    q[3] *= 1.01  # within the norm tolerance: renormalised
    rows = np.column_stack([t, np.zeros((20, 3)), q])
    path = tmp_path / "demo.csv"
    np.savetxt(path, rows, delimiter=",", header="t,x,y,z,qx,qy,qz,qw", comments="")
    with caplog.at_level(logging.INFO, logger="lfd"), counting_repairs() as counts:
        (rec,) = lfd.create("source", "files", path=str(path)).load()
    assert counts["quaternion_sign_flips"] == 10
    assert counts["quaternions_renormalised"] == 1
    np.testing.assert_allclose(rec.arms["left"].pose[:, 3:], np.tile([0.0, 0.0, 0.0, 1.0], (20, 1)))
    assert any("10 quaternion sign flips" in r.getMessage() for r in caplog.records)
