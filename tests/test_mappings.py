"""A long-lived process drops JAX's compiled code before it nears the kernel's limit on
memory mappings (``fitting/_mappings.py``)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import pytest

from seatfit.fitting._mappings import MAPS, mapping_count, mapping_limit, release_if_crowded

pytestmark = pytest.mark.skipif(not MAPS.exists(), reason="needs Linux's /proc")


def compile_distinct(n: int) -> list:
    """``n`` live jitted functions, each compiled once (a dropped function frees its
    executable by itself; the ones a fit keeps alive are what accumulates)."""
    functions = [jax.jit(lambda x, i=i: jnp.linalg.solve(x + i * jnp.eye(4), x)) for i in range(n)]
    for f in functions:
        f(jnp.ones((4, 4))).block_until_ready()
    return functions


def test_crowded_process_releases_its_compiled_code(tmp_path):
    functions = compile_distinct(50)
    before = mapping_count()
    limit = tmp_path / "max_map_count"
    limit.write_text(f"{before // 2}\n")  # the process holds twice the (fake) limit
    assert release_if_crowded(limit=limit)
    # Each executable holds several mappings of its own (code, constants); even one
    # per executable would free 50.
    assert mapping_count() <= before - 50
    # Released code is compiled again on the next call, to the same program.
    x = jnp.ones((4, 4))
    # (float64; a fused and an eager evaluation may differ in the last bits.)
    assert jnp.allclose(functions[7](x), jnp.linalg.solve(x + 7 * jnp.eye(4), x), rtol=1e-12)


def test_a_process_below_the_limit_keeps_its_code(tmp_path):
    functions = compile_distinct(5)
    limit = tmp_path / "max_map_count"
    limit.write_text(f"{4 * mapping_count()}\n")  # holds a quarter: below CROWDED
    before = mapping_count()
    assert not release_if_crowded(limit=limit)
    assert mapping_count() >= before
    del functions


def test_unreadable_files_turn_the_check_off(tmp_path):
    assert mapping_count(tmp_path / "absent") is None
    assert mapping_limit(tmp_path / "absent") is None
    (tmp_path / "garbage").write_text("not a number\n")
    assert mapping_limit(tmp_path / "garbage") is None
    assert not release_if_crowded(limit=tmp_path / "garbage")
    assert mapping_limit() is not None and mapping_limit() > 0
