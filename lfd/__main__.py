"""``python -m lfd``: the Hydra application (see :mod:`lfd.app`)."""

from lfd.app import main

if __name__ == "__main__":
    main()
