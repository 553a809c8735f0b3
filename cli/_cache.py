"""The persistent JAX compilation cache of the ``seatfit`` command.

Compiling the fitting engine for a model takes seconds; with the cache a second run
(``seatfit rank`` again, another dataset of the same shape) loads the compiled code
instead. On by default, in ``$XDG_CACHE_HOME/seatfit/jax`` (``~/.cache/seatfit/jax``
without ``XDG_CACHE_HOME``). ``SEATFIT_CACHE_DIR=DIR`` puts it elsewhere;
``SEATFIT_CACHE_DIR=`` (empty) or ``seatfit --no-cache ...`` turns it off. Every
compilation is cached, however short: a ranking compiles many small functions too.

The settings reach JAX through its environment variables when JAX is not imported
yet (the commands import it lazily), through ``jax.config`` otherwise. They hold for
one command (:func:`persistent`): a command run in-process (``seatfit.cli.main`` in a
notebook or a test) leaves the caller's JAX as it found it, so that the caller's own
compilations are not written to the command's cache.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator, Mapping
from pathlib import Path

ENV = "SEATFIT_CACHE_DIR"
#: The JAX options the cache is made of; the folder is the one that turns it on.
OPTIONS = (
    "jax_compilation_cache_dir",
    "jax_persistent_cache_min_compile_time_secs",
    "jax_persistent_cache_min_entry_size_bytes",
)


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
    values = (None if directory is None else str(directory), 0.0, 0)
    _apply(dict(zip(OPTIONS, values, strict=True)))
    return directory


@contextlib.contextmanager
def persistent(disabled: bool = False) -> Iterator[Path | None]:
    """The cache of :func:`configure` for the body of the ``with``; afterwards the
    environment variables and, where JAX is imported by then, ``jax.config`` hold
    what they held before (an unset folder turns the cache off), and JAX's cache
    object is reset so that it reads them again at the next compilation."""
    environ = {name: os.environ.get(name.upper()) for name in OPTIONS}
    jax = sys.modules.get("jax")
    before = {name: getattr(jax.config, name) for name in OPTIONS} if jax else None
    try:
        yield configure(disabled)
    finally:
        for name, value in environ.items():
            if value is None:
                os.environ.pop(name.upper(), None)
            else:
                os.environ[name.upper()] = value
        if "jax" in sys.modules:
            jax = sys.modules["jax"]
            if before is None:
                before = {OPTIONS[0]: environ[OPTIONS[0]]}
            for name, value in before.items():
                jax.config.update(name, value)
            from jax.experimental.compilation_cache import compilation_cache

            compilation_cache.reset_cache()


def _apply(settings: Mapping[str, object]) -> None:
    for name, value in settings.items():
        if "jax" in sys.modules:
            sys.modules["jax"].config.update(name, value)
        elif value is None:
            os.environ.pop(name.upper(), None)
        else:
            os.environ[name.upper()] = str(value)
