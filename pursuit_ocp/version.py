"""The installed version of pursuit_ocp, read once from the package metadata.

``pyproject.toml`` is the one place the version is written; an installed
distribution carries it, and this module reads it from there. A source tree
that was never installed has no metadata: its version is ``0+unknown``.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__", "DISTRIBUTION"]

#: The distribution name on the package index.
DISTRIBUTION = "pursuit-ocp"

try:
    __version__: str = version(DISTRIBUTION)
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0+unknown"
