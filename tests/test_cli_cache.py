"""The CLI's persistent compilation cache: where it lives, and that it is used or not."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from seatfit.cli._cache import cache_directory

# Configure as the CLI does, then compile one small function; print what is in the cache.
PROGRAM = """
import os, sys
from seatfit.cli import _cache
folder = _cache.configure(disabled=sys.argv[1] == "off")
import jax
jax.jit(lambda x: x * 2.0 + 1.0)(3.0).block_until_ready()
root = os.environ.get("SEATFIT_CACHE_DIR", "")
print(folder, sum(len(f) for _, _, f in os.walk(root)) if root else -1)
"""


def test_cache_directory_follows_the_environment():
    assert cache_directory({"XDG_CACHE_HOME": "/x/cache"}) == Path("/x/cache/seatfit/jax")
    assert cache_directory({}) == Path.home() / ".cache" / "seatfit" / "jax"
    assert cache_directory({"SEATFIT_CACHE_DIR": "/y", "XDG_CACHE_HOME": "/x"}) == Path("/y")
    assert cache_directory({"SEATFIT_CACHE_DIR": ""}) is None
    assert cache_directory({"SEATFIT_CACHE_DIR": "  "}) is None


def run(tmp_path, setting: str, env_dir: str) -> list[str]:
    env = {"SEATFIT_CACHE_DIR": env_dir, "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    done = subprocess.run(
        [sys.executable, "-c", PROGRAM, setting],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr
    return done.stdout.split()


def test_compilations_are_cached_even_when_short(tmp_path):
    folder, count = run(tmp_path, "on", str(tmp_path / "cache"))
    assert folder == str(tmp_path / "cache")
    # A trivial jit compiles in milliseconds: it is cached only because the minimum
    # compile time is 0.
    assert int(count) >= 1


def test_no_cache_writes_nothing(tmp_path):
    folder, count = run(tmp_path, "off", str(tmp_path / "cache"))
    assert folder == "None"
    assert int(count) == 0
    folder, count = run(tmp_path, "on", "")  # SEATFIT_CACHE_DIR="" disables too
    assert folder == "None" and int(count) == -1
    assert not (tmp_path / ".cache").exists()
