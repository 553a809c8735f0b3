"""Package versions recorded with every saved result, for reproducibility."""

from __future__ import annotations

import platform
from importlib import metadata

PACKAGES = ("seatfit", "jax", "jaxlib", "numpy", "scipy", "lmfit", "pandas", "matplotlib")


def package_versions() -> dict[str, str]:
    """Versions of Python and of seatfit's dependencies (``"missing"`` if absent)."""
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "missing"
    return versions
