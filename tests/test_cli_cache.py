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


# A command run in-process, then a compilation of the caller's own: the command's
# compilations are in the cache, the caller's is not. ``sys.argv[1]`` says whether
# JAX is imported before the command (the settings go through jax.config) or by it
# (through the environment).
IN_PROCESS = """
import os, sys
if sys.argv[1] == "before":
    import jax
from seatfit.cli import main
root = os.environ["SEATFIT_CACHE_DIR"]
assert main(["simulate", "2dof", "--out", os.path.join(sys.argv[2], "c.csv")]) == 0
import jax
after_command = sum(len(f) for _, _, f in os.walk(root))
jax.jit(lambda x: x * 3.0 - 7.0)(2.0).block_until_ready()
print(after_command, sum(len(f) for _, _, f in os.walk(root)),
      jax.config.jax_compilation_cache_dir, os.environ.get("JAX_COMPILATION_CACHE_DIR"))
"""


def test_an_in_process_command_leaves_the_callers_jax_uncached(tmp_path):
    for when in ("before", "during"):
        env = {
            "SEATFIT_CACHE_DIR": str(tmp_path / when),
            "PATH": "/usr/bin:/bin",
            "HOME": str(tmp_path),
        }
        done = subprocess.run(
            [sys.executable, "-c", IN_PROCESS, when, str(tmp_path)],
            capture_output=True,
            text=True,
            env=env,
            timeout=300,
        )
        assert done.returncode == 0, done.stderr
        after_command, after_caller, setting, variable = done.stdout.split()
        assert int(after_command) >= 1, when
        assert int(after_caller) == int(after_command), when
        assert (setting, variable) == ("None", "None"), when
