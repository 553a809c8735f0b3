"""Keep the test session's JAX compilation cache out of the user's cache directory.

The CLI turns a persistent cache on by default (``cli/_cache.py``); tests that run it,
in-process or as subprocesses (which inherit the environment), write to one
temporary folder per session instead of ``~/.cache/seatfit``.
"""

import os
import tempfile

if "SEATFIT_CACHE_DIR" not in os.environ:
    os.environ["SEATFIT_CACHE_DIR"] = tempfile.mkdtemp(prefix="seatfit-test-cache-")
