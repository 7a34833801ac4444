"""The example notebooks are stored clean (nbformat v4, no outputs) and run headless.

Each notebook is executed by ``nbclient`` in a fresh kernel with a per-cell timeout, so a
call that blocks (e.g. meshcat's ``wait()`` or ``get_image()`` without a browser) fails the
test instead of hanging it. A last cell, added here and not stored, checks that the notebook
closed every meshcat server it started.

A notebook with its own test file (:data:`RUN_ELSEWHERE`) is executed there only, once,
with its figure checks appended to the same last cell.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient", reason="pip install nbclient ipykernel")
pytest.importorskip("ipykernel", reason="pip install ipykernel")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "examples" / "notebooks").glob("*.ipynb"))
CELL_TIMEOUT = 60  # s; each notebook runs in ~10 s
#: Notebooks executed by their own test file (with their figure checks), not here.
RUN_ELSEWHERE = {"05_mujoco_vs_ideal": "test_plants_mujoco_notebook.py"}

_CHECK_SERVERS = """
import os

import psutil

from motionforce.viz import server as _mf_server

_left = [s for s in list(_mf_server._LIVE) if s.running]
_procs = [
    p
    for p in psutil.Process(os.getpid()).children(recursive=True)
    if p.status() != psutil.STATUS_ZOMBIE
    and "motionforce.viz._server_main" in " ".join(p.cmdline())
]
assert not _left and not _procs, f"meshcat servers left running: {_left} {_procs}"
"""


def test_notebooks_are_present() -> None:
    names = [p.name for p in NOTEBOOKS]
    assert len(names) >= 4, names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_stored_without_outputs(path: Path) -> None:
    book = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    assert book.nbformat == 4
    nbformat.validate(book)
    for cell in book.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, (
                f"{path.name}: strip the outputs before committing (render_static embeds MBs)"
            )
    sources = "\n".join(c.source for c in book.cells if c.cell_type == "code")
    assert ".close()" in sources, f"{path.name} must close its meshcat server"
    assert "(eqn" in "\n".join(c.source for c in book.cells if c.cell_type == "markdown")


def run_notebook(path: Path, check: str, workdir: Path, timeout: int = CELL_TIMEOUT) -> list:
    """Execute the notebook at ``path`` headless in ``workdir`` with the code cell ``check``
    appended; return the error outputs (empty when every cell ran)."""
    book = nbformat.read(path, as_version=4)
    book.cells.append(nbformat.v4.new_code_cell(check))
    client = nbclient.NotebookClient(
        book,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(workdir)}},
    )
    client.execute()
    return [
        out
        for cell in book.cells
        if cell.cell_type == "code"
        for out in cell.outputs
        if out.output_type == "error"
    ]


@pytest.mark.parametrize(
    "path", [p for p in NOTEBOOKS if p.stem not in RUN_ELSEWHERE], ids=lambda p: p.stem
)
def test_notebook_runs_headless(path: Path, tmp_path: Path) -> None:
    assert run_notebook(path, _CHECK_SERVERS, tmp_path) == []
