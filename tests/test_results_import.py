"""Reading and rendering results, and the commands that only read files, need neither
the engine nor JAX."""

from __future__ import annotations

import subprocess
import sys

import pytest


def test_importing_reports_leaves_jax_out():
    code = (
        "import seatfit.reports, sys; "
        "assert 'jax' not in sys.modules; assert 'seatfit.fitting' not in sys.modules"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_commands_that_only_read_files_start_without_jax():
    # Building every command's options and running the reading commands: a command
    # that imports the engine to learn a default starts seconds later.
    code = (
        "import sys; from seatfit.cli import main; "
        "assert main(['inspect', 'demo']) == 0; assert main(['datasets']) == 0; "
        "assert 'jax' not in sys.modules, 'jax imported'; "
        "assert 'seatfit.fitting' not in sys.modules, 'seatfit.fitting imported'"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


@pytest.mark.parametrize(
    "data",
    [["synthetic_2dof", "2dof"], ["synthetic_2dof", "synthetic_4dof", "2dof", "--shared=m_*"]],
)
def test_a_fit_stopped_by_bad_input_loads_neither_scipy_stats_nor_matplotlib(data):
    # Each takes about a second to import; a bad option is refused before the fit needs
    # them (starts, intervals) or has a result to draw. A single and a joint fit.
    arguments = ["fit", *data, "--starts", "0", "--out", "never"]
    code = (
        "import sys; from seatfit.cli import main; "
        f"code = main({arguments!r}); "
        "assert code == 2, code; "
        "loaded = [m for m in ('scipy.stats', 'matplotlib') if m in sys.modules]; "
        "assert not loaded, loaded"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]


def test_a_simulation_with_a_bad_figure_name_is_refused_before_jax():
    # The response would compile the model first: seconds for a refusal.
    code = (
        "import sys; from seatfit.cli import main; "
        "code = main(['simulate', '4dof', '--plot', 'never.xyz', '--out', 'never.csv']); "
        "assert code == 2, code; assert 'jax' not in sys.modules, 'jax imported'"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
