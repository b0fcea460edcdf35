"""The package version, in a module of its own so that any layer can cite it without importing
the package's ``__init__`` (which re-exports the public API from every layer)."""

__version__ = "0.1.0"
