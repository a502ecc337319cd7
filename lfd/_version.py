"""lfd's version, in a module of its own: every layer may import it without importing ``lfd``'s API."""

__version__ = "0.1.0"
