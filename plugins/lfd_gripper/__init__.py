"""lfd built-in plugin ``lfd_gripper``: the segmenter ``gripper`` (paper section 3.2).

See :mod:`lfd_gripper.segmenter` for what it does and its parameters.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``segmenter=gripper``."""
    from lfd_gripper.segmenter import GripperSegmenter

    registry.add("segmenter", "gripper", GripperSegmenter)
