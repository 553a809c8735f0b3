"""docs/tutorial.ipynb runs from top to bottom, in a kernel of this test's Python."""

import json
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[1] / "docs" / "tutorial.ipynb"
#: Seconds any one cell may take (the ranking cell is the longest: ~8 fits of 8 starts).
CELL_TIMEOUT_S = 300
KERNEL = "seatfit-tutorial-test"


def _kernel_spec(folder: Path) -> None:
    """A kernel spec that starts ipykernel with this interpreter (the project's venv),
    whatever ``python3`` kernel the machine may have installed elsewhere."""
    spec = folder / "kernels" / KERNEL
    spec.mkdir(parents=True)
    argv = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    spec.joinpath("kernel.json").write_text(
        json.dumps({"argv": argv, "display_name": KERNEL, "language": "python"})
    )


def test_tutorial_notebook_runs(tmp_path, monkeypatch):
    _kernel_spec(tmp_path / "jupyter")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    # The notebook is kept without outputs: what a reader sees first is the code.
    assert all(not cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code")
    work = tmp_path / "work"
    work.mkdir()
    client = NotebookClient(
        notebook,
        timeout=CELL_TIMEOUT_S,
        kernel_name=KERNEL,
        resources={"metadata": {"path": str(work)}},
    )
    started = time.perf_counter()
    client.execute()  # raises CellExecutionError, with the cell and traceback, on failure
    elapsed = time.perf_counter() - started
    outputs = [o for cell in notebook.cells for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 2, "the fit and comparison figures are shown"
    assert not list(work.iterdir()), "the tutorial writes nothing into its working folder"
    print(f"tutorial ran in {elapsed:.1f} s")
