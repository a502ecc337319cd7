"""lfd built-in plugin ``lfd_pybullet``: the simulated dual-arm robot cell.

- ``source=sim``: :class:`~lfd_pybullet.source.SimSource`, simulated kinesthetic teaching.
- ``scene=sim``: :class:`~lfd_pybullet.scene.SimScene`, the simulated camera's view of the table.
- ``executor=pybullet``: :class:`~lfd_pybullet.executor.PybulletExecutor`, the preview and the
  execution on the simulated cell.
- :mod:`lfd_pybullet.world`: the pybullet cell itself (:class:`~lfd_pybullet.world.World`),
  shared by the source and the executor.

Registration imports only numpy and the lfd core: pybullet loads when a world is built.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register ``source=sim``, ``scene=sim`` and ``executor=pybullet``."""
    from lfd_pybullet.executor import PybulletExecutor
    from lfd_pybullet.scene import SimScene
    from lfd_pybullet.source import SimSource

    registry.add("source", "sim", SimSource)
    registry.add("scene", "sim", SimScene)
    registry.add("executor", "pybullet", PybulletExecutor)
