"""The version of frictionwrench, in one place (the package, the command line and run metadata read it)."""

__version__ = "0.1.0"
