"""lfd built-in plugin ``lfd_pybullet``: the simulated dual-arm robot cell.

- ``source=sim``: :class:`~lfd_pybullet.source.SimSource`, simulated kinesthetic teaching.
- ``scene=sim``: :class:`~lfd_pybullet.scene.SimScene`, the simulated camera's view of the table.
- :mod:`lfd_pybullet.world`: the pybullet cell itself (:class:`~lfd_pybullet.world.World`),
  shared by the source and the executor.

Registration imports only numpy and the lfd core: pybullet loads when a world is built.
"""

from lfd import hookimpl


@hookimpl
def lfd_register(registry):
    """Register this plugin's stage implementations."""
    from lfd_pybullet.scene import SimScene
    from lfd_pybullet.source import SimSource

    registry.add("source", "sim", SimSource)
    registry.add("scene", "sim", SimScene)
    # --- executor: registered here by the executor's author (lfd_pybullet/executor.py) ---
    from lfd_pybullet.executor import PybulletExecutor

    registry.add("executor", "pybullet", PybulletExecutor)
