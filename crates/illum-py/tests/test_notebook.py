"""examples/lecture.ipynb executes from top to bottom, and is committed without outputs."""

import nbclient
import nbformat


def test_the_notebook_is_committed_without_outputs(root):
    nb = nbformat.read(root / "examples" / "lecture.ipynb", as_version=4)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code
    for c in code:
        assert c.outputs == [] and c.execution_count is None, c.source[:60]


def test_the_notebook_executes(root, tmp_path):
    nb = nbformat.read(root / "examples" / "lecture.ipynb", as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(root / "examples")}})
    client.execute()          # raises CellExecutionError on the first cell that fails
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    # The three lines' render, and one figure per model: ambient, Lambert, Phong,
    # Blinn-Phong, attenuation, depth cue.
    assert len(pngs) == 7
    printed = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "0.487281" in printed           # the explained pixel
