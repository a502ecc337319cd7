"""lfd built-in plugin ``lfd_rgbd``: the paper's environmental perception module.

- ``perception=truth``: :class:`~lfd_rgbd.truth.TruthPerception`, the simulator's objects as they are.
- ``perception=rgbd``: :class:`~lfd_rgbd.perception.RgbdPerception`, objects from a depth camera's point
  cloud (supporting plane, clusters above it, yaw-only oriented boxes, stable names), in numpy, scipy
  and scikit-learn's dependencies only (no Open3D).
- ``scene=cloud``: :class:`~lfd_rgbd.scene.CloudScene`, the online scene from a point-cloud file
  (PCD ascii/binary/binary_compressed, PLY) seen through the configured perception.

Registration imports only numpy and the lfd core.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``perception=truth``, ``perception=rgbd`` and ``scene=cloud``."""
    from lfd_rgbd.perception import RgbdPerception
    from lfd_rgbd.scene import CloudScene
    from lfd_rgbd.truth import TruthPerception

    registry.add("perception", "truth", TruthPerception)
    registry.add("perception", "rgbd", RgbdPerception)
    registry.add("scene", "cloud", CloudScene)
