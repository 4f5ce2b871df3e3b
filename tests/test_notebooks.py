"""The notebooks run top to bottom (at small sizes: ROCKETJAX_QUICK=1) so they cannot rot, and
each asserts what it shows (cells with ``assert`` against the paper or the notebook's own
claims: a failing assertion is a cell error, which fails the test)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    monkeypatch.setenv("ROCKETJAX_QUICK", "1")
    # the kernel runs in tmp_path; the rocket-file notebook finds the examples through this
    monkeypatch.setenv("ROCKETJAX_EXAMPLES", str(ROOT / "examples"))
    notebook = nbformat.read(path, as_version=4)
    code = [cell.source for cell in notebook.cells if cell.cell_type == "code"]
    assert any("\nassert " in "\n" + source for source in code), f"{path.name} asserts nothing"
    client = NotebookClient(
        notebook,
        timeout=900,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()
    errors = [
        o
        for cell in notebook.cells
        if cell.cell_type == "code"
        for o in cell.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
