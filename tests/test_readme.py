"""The README's Python example runs and does what it says (the paper's error law holds)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _python_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_example_runs_and_tracks_the_lti_error_law() -> None:
    (code,) = _python_blocks()
    ns: dict[str, object] = {}
    cwd = os.getcwd()
    try:
        os.chdir(ROOT)
        exec(compile(code, "README.md", "exec"), ns)
    finally:
        os.chdir(cwd)
    log = ns["log"]
    # independent reference: e'' + 15 e' + 75 e + 125 int e = 0 (triple pole at -5) from
    # e(0) = -0.1, e'(0) = 0 (project() moved only q2 and kept qd1 = 0.5 = q1D_d(0)):
    # int e = (-0.1 t - 0.5 t^2) exp(-5 t), so e = (-0.1 - 0.5 t + 2.5 t^2) exp(-5 t)
    t = log.t  # type: ignore[attr-defined]
    expected = (-0.1 - 0.5 * t + 2.5 * t**2) * np.exp(-5.0 * t)
    np.testing.assert_allclose(log.e[:, 0], expected, rtol=0, atol=1e-9)  # type: ignore[attr-defined]
    assert np.abs(log.force_error).max() < 1e-9  # type: ignore[attr-defined]
