"""The persistent JAX compilation cache of the ``seatfit`` command.

Compiling the fitting engine for a model takes seconds; with the cache a second run
(``seatfit rank`` again, another dataset of the same shape) loads the compiled code
instead. On by default, in ``$XDG_CACHE_HOME/seatfit/jax`` (``~/.cache/seatfit/jax``
without ``XDG_CACHE_HOME``). ``SEATFIT_CACHE_DIR=DIR`` puts it elsewhere;
``SEATFIT_CACHE_DIR=`` (empty) or ``seatfit --no-cache ...`` turns it off. Every
compilation is cached, however short: a ranking compiles many small functions too.

The settings reach JAX through its environment variables when JAX is not imported
yet (the commands import it lazily), through ``jax.config`` otherwise.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from pathlib import Path

ENV = "SEATFIT_CACHE_DIR"


def cache_directory(environ: Mapping[str, str] = os.environ) -> Path | None:
    """Where the cache lives, or None when ``SEATFIT_CACHE_DIR`` is set but empty."""
    if ENV in environ:
        value = environ[ENV].strip()
        return Path(value).expanduser() if value else None
    base = environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(base) if base else Path.home() / ".cache") / "seatfit" / "jax"


def configure(disabled: bool = False) -> Path | None:
    """Turn the persistent compilation cache on (unless ``disabled``); returns its folder.

    A folder that cannot be created only turns the cache off: caching is an
    optimisation, never a reason for a command to fail.
    """
    directory = None if disabled else cache_directory()
    if directory is not None:
        try:
            directory.mkdir(parents=True, exist_ok=True)
        except OSError:
            directory = None
    settings = {
        "jax_compilation_cache_dir": None if directory is None else str(directory),
        "jax_persistent_cache_min_compile_time_secs": 0.0,
        "jax_persistent_cache_min_entry_size_bytes": 0,
    }
    for name, value in settings.items():
        if "jax" in sys.modules:
            sys.modules["jax"].config.update(name, value)
        elif value is None:
            os.environ.pop(name.upper(), None)
        else:
            os.environ[name.upper()] = str(value)
    return directory
