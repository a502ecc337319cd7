"""Fig. 9: the gripper status mapped onto the learned trajectory."""

from __future__ import annotations

import numpy as np

from lfd.app.figures.tasks import figure_gripper_mapping


def test_figure_marks_the_action_points(tmp_path, assembly):
    fig = figure_gripper_mapping(assembly, "left")
    top, bottom = fig.axes
    z = top.lines[0].get_ydata()
    np.testing.assert_array_equal(z, assembly.arms["left"].trajectory.pose[:, 2])
    marked = [ln.get_ydata()[0] for ln in top.lines[1:]]
    points = [a.start for a in assembly.actions if a.arm == "left" and a.kind in ("grasp", "release")]
    np.testing.assert_allclose(marked, z[points])
    status = bottom.lines[0].get_ydata()
    assert status.max() == 1 and status[points[0]] == 1 and status[points[1]] == 0
    fig.savefig(tmp_path / "fig9.png")
    assert (tmp_path / "fig9.png").stat().st_size > 1000
