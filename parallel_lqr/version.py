"""The package version, in one place (the package and the generated files quote it)."""

__version__ = "0.1.0"
