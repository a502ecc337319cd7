"""``python -m lfd``: the Hydra application (see :mod:`lfd.app.cli`)."""

from lfd.app.cli import cli

if __name__ == "__main__":
    cli()
