"""``seatfit fit`` answers bad input with one line and exit status 2, writing nothing."""

from __future__ import annotations

import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

CASES = {
    "unknown model": (["synthetic_2dof", "3dof"], "unknown model '3dof'"),
    "missing file": (["no_such_file.csv", "2dof"], "no_such_file.csv"),
    "unknown response": (["synthetic_2dof", "2dof", "--response", "tr_knee"], "no 'tr_knee'"),
    "empty band": (["synthetic_2dof", "2dof", "--fmin", "12", "--fmax", "3"], "--fmin"),
    "unknown parameter": (["synthetic_2dof", "2dof", "--fix", "k_knee*"], "matches no parameter"),
    "zero starts": (["synthetic_2dof", "2dof", "--starts", "0"], "--starts"),
    "zero workers": (["synthetic_2dof", "2dof", "--workers", "0"], "--workers must be at least 1"),
    "bad refine": (["synthetic_2dof", "2dof", "--refine", "-1"], "--refine"),
    "unknown preset": (["synthetic_2dof", "2dof", "--preset", "nobody"], "no preset 'nobody'"),
    "budget in minutes": (["synthetic_2dof", "2dof", "--budget", "5m"], "'5m' is neither"),
    "zero seconds": (["synthetic_2dof", "2dof", "--budget", "0s"], "--budget must be a positive"),
}


@pytest.fixture(scope="module")
def outcomes(tmp_path_factory):
    root = tmp_path_factory.mktemp("badfit")

    def run(item):
        name, (argv, _) = item
        out = root / name.replace(" ", "_")
        proc = subprocess.run(
            [sys.executable, "-m", "seatfit.cli", "fit", *argv, "--out", str(out)],
            capture_output=True,
            text=True,
            timeout=300,
        )
        return name, (proc, out)

    # Subprocesses in parallel: each pays the interpreter and JAX start-up.
    with ThreadPoolExecutor(4) as pool:
        return dict(pool.map(run, CASES.items()))


@pytest.mark.parametrize("case", list(CASES))
def test_bad_fit_input_is_one_line(outcomes, case):
    proc, out = outcomes[case]
    expected = CASES[case][1]
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatfit: error:"), proc.stderr
    assert expected in lines[0]
    assert "Traceback" not in proc.stderr
    assert not out.exists(), "a failed fit must not write its output folder"
