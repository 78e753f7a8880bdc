"""The package's version: one constant, read by the build (pyproject.toml) and by every
module that writes it (the trace header, the CLI, the viewer), so that none of them
imports the package it is part of."""

__version__ = "0.2.0"
