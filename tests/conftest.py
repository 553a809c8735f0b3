"""Keep the test session's JAX compilation cache out of the user's cache directory,
free each test module's compiled code when the module ends, and run the longest files
first.

The CLI turns a persistent cache on by default (``cli/_cache.py``); tests that run it,
in-process or as subprocesses (which inherit the environment), write to one
temporary folder per session instead of ``~/.cache/seatfit``. The folder is removed
when the session ends (a full run leaves about 30 MB there otherwise); a folder given
by the caller's ``SEATFIT_CACHE_DIR`` is the caller's and is kept.

The test processes use that folder too, for every compilation of a second or more:
many modules fit the same model to curves of the same shape, and since each module's
compiled code is freed when it ends (below), the next one would compile the engine
again. From the cache it loads the same executable, so results do not change.

XLA's CPU backend maps about twenty memory regions for each compiled executable, and
JAX keeps every executable of a live function. The suite compiles thousands of
distinct ones (every model, curve set and frequency grid is a shape of its own) in one
process, and Linux refuses a process more than ``vm.max_map_count`` (65530) mappings:
the next compilation then dies inside XLA (a segfault, or an abort in the cache write).
``jax.clear_caches()`` after each module releases them; the next module recompiles
what it needs (a module's fixtures are shared within it, not across modules).
"""

import os
import shutil
import sys
import tempfile

import pytest

_SESSION_CACHE = None
if "SEATFIT_CACHE_DIR" not in os.environ:
    _SESSION_CACHE = tempfile.mkdtemp(prefix="seatfit-test-cache-")
    os.environ["SEATFIT_CACHE_DIR"] = _SESSION_CACHE
#: Compilations shorter than this (seconds) are not worth a file in the cache.
_CACHED_FROM_S = 1.0


def pytest_configure(config):
    folder = os.environ["SEATFIT_CACHE_DIR"].strip()
    if folder:  # SEATFIT_CACHE_DIR="" turns the cache off, as for the CLI
        import jax

        jax.config.update("jax_compilation_cache_dir", folder)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", _CACHED_FROM_S)


def pytest_unconfigure(config):
    if _SESSION_CACHE is not None:
        shutil.rmtree(_SESSION_CACHE, ignore_errors=True)


@pytest.fixture(autouse=True, scope="module")
def _release_compiled_code():
    yield
    if "jax" in sys.modules:
        sys.modules["jax"].clear_caches()


#: The longest test files, longest first, run before the others: `make test` hands whole
#: files to its worker processes in collection order (a worker takes the next file
#: once two or fewer of its tests are left), so a long file collected late would leave
#: one worker running alone at the end. Ordered by their seconds in a full run (setup,
#: call and teardown summed; each 70-250 s, the other files under 70 s).
LONGEST_FIRST = (
    "test_fit_protocol.py",
    "test_search_recovery.py",
    "test_report_demo.py",
    "test_search.py",
    "test_benchmarks_quick.py",
    "test_cohort.py",
    "test_rank_recovery.py",
    "test_rank_recovery_bundled.py",
    "test_nist_strd.py",
    "test_rank_cli.py",
    "test_engine_lanes.py",
    "test_tutorial.py",
)


def pytest_collection_modifyitems(items):
    def position(item):
        name = item.path.name
        return LONGEST_FIRST.index(name) if name in LONGEST_FIRST else len(LONGEST_FIRST)

    items.sort(key=position)  # stable: the order within a file stays
