"""The MuJoCo notebook runs headless and shows the issue-12 figures (one execution).

``examples/notebooks/05_mujoco_vs_ideal.ipynb`` is executed here only
(``test_notebooks.RUN_ELSEWHERE`` leaves it out of that file's runs; its stored-clean check
stays there), by ``nbclient`` in a fresh kernel with a per-cell timeout. A last cell, added
here, checks that it closed every meshcat server it started, then the notebook's own
figures against the must-show bounds.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient", reason="pip install nbclient ipykernel")
pytest.importorskip("ipykernel", reason="pip install ipykernel")
pytest.importorskip("mujoco")

from test_notebooks import _CHECK_SERVERS, RUN_ELSEWHERE, run_notebook  # noqa: E402 - one copy

NOTEBOOK = (
    Path(__file__).resolve().parents[1] / "examples" / "notebooks" / "05_mujoco_vs_ideal.ipynb"
)
CELL_TIMEOUT = 120  # s; the two 0.6 s runs take ~10-40 s on a loaded machine

# the server check of test_notebooks.py, then this notebook's figures: the must-show bounds
# of issue 12 over its 0.6 s run
_CHECK = (
    _CHECK_SERVERS
    + """
assert mj.contact_loss_steps == 0
assert np.sqrt(np.mean(tangential_error(mj)[window] ** 2)) <= 20e-6
assert np.sqrt(np.mean((mj.wrench_desired - mj.wrench)[window, 2] ** 2)) <= 10e-3
"""
)


def test_this_file_is_where_the_notebook_runs() -> None:
    assert RUN_ELSEWHERE[NOTEBOOK.stem] == Path(__file__).name


def test_the_notebook_runs_headless(tmp_path: Path) -> None:
    assert run_notebook(NOTEBOOK, _CHECK, tmp_path, timeout=CELL_TIMEOUT) == []
