"""Reading and rendering results needs neither the engine nor JAX."""

from __future__ import annotations

import subprocess
import sys


def test_importing_reports_leaves_jax_out():
    code = (
        "import seatfit.reports, sys; "
        "assert 'jax' not in sys.modules; assert 'seatfit.fitting' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
