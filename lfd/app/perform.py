"""What ``stage=`` runs: a part of the flow (:mod:`lfd.app.flow`), or one of the other stages (:mod:`lfd.app.commands`).

Apart from the flow, so that the commands may use the flow's steps (``stage=export`` loads recordings as
``stage=learn`` does) without an import circle.
"""

from __future__ import annotations

from lfd.app.flow import acquire, learn, load, online
from lfd.app.run import Run

__all__ = ["perform"]


def perform(run: Run) -> int:
    """Run the part of the flow that ``stage`` names, or its command; return the exit status."""
    stage = run.summary.stage
    if stage == "library":
        from lfd.app.commands.library import library_command

        return library_command(run)
    if stage == "correct":
        from lfd.app.commands.correct import correct_command

        return correct_command(run)
    if stage == "export":
        from lfd.app.commands.export import export_command

        return export_command(run)
    if stage in ("acquire", "all"):
        acquire(run)
        if stage == "acquire":
            return 0
    task = learn(run, load(run)) if stage in ("learn", "all") else None
    if stage == "online" or (stage == "all" and task is not None):
        return online(run)
    return 0
