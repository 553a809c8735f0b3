"""A reader that stops early (``seatfit inspect demo | head -1``) gets no traceback."""

from __future__ import annotations

import subprocess
import sys


def test_a_closed_pipe_ends_the_command_without_a_traceback():
    child = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys; from seatfit.cli import main; sys.exit(main())",
            "inspect",
            "demo",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    child.stdout.close()  # before the command, still importing, has written anything
    stderr = child.stderr.read().decode()
    assert child.wait(timeout=120) == 1, stderr
    assert stderr == "", stderr
