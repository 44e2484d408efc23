"""The package's version (the facade re-exports it as ``beltcore.__version__``)."""

__version__ = "0.1.0"
