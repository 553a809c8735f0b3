"""Package versions recorded with every saved result, for reproducibility."""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path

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


def source_commit() -> str | None:
    """The git commit of seatfit's source tree, with ``+modified`` when tracked files
    differ from it; None when the package is not the top of a git checkout (an installed
    copy, an archive). The package version alone does not tell two benchmark runs' code apart."""
    root = Path(__file__).resolve().parents[1]
    try:
        top, head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--show-toplevel", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.split()
        # An installed copy inside some other repository is not seatfit's checkout.
        if Path(top).resolve() != root:
            return None
        changed = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError, ValueError):
        return None
    return f"{head}+modified" if changed else head
