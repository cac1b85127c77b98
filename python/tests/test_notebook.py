"""examples/python/figure5.ipynb runs from the first cell to the last (nbclient, a real kernel)."""
import nbclient  # Debian's python3-nbclient, python3-ipykernel (the kernel), python3-matplotlib
import nbformat

from conftest import SOURCE


def test_the_figure5_notebook_runs():
    path = SOURCE / "examples" / "python" / "figure5.ipynb"
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(path.parent)}})
    client.execute()  # raises CellExecutionError with the cell's traceback on an error
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 3  # the errors, the sweep, the poles
    text = "".join(o.get("text", "") for o in outputs)
    assert "complete" in text and "slowest pole" in text
