"""The package version (``kinechain.__version__``, ``kinechain --version``)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
