"""Keep the test session's JAX compilation cache out of the user's cache directory.

The CLI turns a persistent cache on by default (``cli/_cache.py``); tests that run it,
in-process or as subprocesses (which inherit the environment), write to one
temporary folder per session instead of ``~/.cache/seatfit``. The folder is removed
when the session ends (a full run leaves about 30 MB there otherwise); a folder given
by the caller's ``SEATFIT_CACHE_DIR`` is the caller's and is kept.
"""

import os
import shutil
import tempfile

_SESSION_CACHE = None
if "SEATFIT_CACHE_DIR" not in os.environ:
    _SESSION_CACHE = tempfile.mkdtemp(prefix="seatfit-test-cache-")
    os.environ["SEATFIT_CACHE_DIR"] = _SESSION_CACHE


def pytest_unconfigure(config):
    if _SESSION_CACHE is not None:
        shutil.rmtree(_SESSION_CACHE, ignore_errors=True)
