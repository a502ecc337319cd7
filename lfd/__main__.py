"""``python -m lfd``: the Hydra application (see :mod:`lfd.app`)."""

from lfd.app import cli

if __name__ == "__main__":
    cli()
