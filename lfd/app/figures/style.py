"""What every figure shares, in a leaf that the figure modules import (and not one another)."""

from __future__ import annotations

__all__ = ["SIGMAS"]

#: the width of every band and ellipse, in standard deviations (+-2: about 95 % of a Gaussian)
SIGMAS = 2
