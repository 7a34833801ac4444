"""The documentation site builds with warnings as errors, and keeps its promises.

``python -m sphinx -W -b html docs OUT``: a broken cross-reference, a docstring that does
not render, a missing figure or a page left out of the table of contents fails here. The
pages must also cover every public module (the API pages are generated from the installed
package) and carry the corrected equations, so that no reference points outside the repo.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("docs_html")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            str(DOCS),
            str(out),
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


def test_the_site_builds_without_warnings(site: Path) -> None:
    for page in ("index", "getting-started", "method", "conventions", "sampled-time", "api"):
        assert (site / f"{page}.html").is_file(), page


def test_every_public_module_has_an_api_page(site: Path) -> None:
    sys.path.insert(0, str(DOCS))
    try:
        import conf  # the docs' own list, from the installed package
    finally:
        sys.path.remove(str(DOCS))
    modules = conf.public_modules()
    assert {"motionforce", "motionforce.analysis", "motionforce.controller"} <= set(modules)
    assert "motionforce.apps.paper.build" in modules
    for name in modules:
        html = (site / "api" / f"{name}.html").read_text()
        assert f"{name}" in html


def test_one_page_per_worked_example_with_its_figures(site: Path) -> None:
    scripts = sorted(p.stem for p in (ROOT / "examples").glob("*.py"))
    for name in scripts:
        html = (site / "examples" / f"{name}.html").read_text()
        assert html.count("<img") >= 2, name


def test_the_corrected_equations_are_in_the_repository(site: Path) -> None:
    method = (DOCS / "method.md").read_text()
    for eqn in ("(2.3)", "(3.7)", "(4.24)", "(16')", "(5.2)", "(5.8)", "Remark 4.3"):
        assert eqn in method
    for path in (ROOT / "motionforce").rglob("*.py"):
        if "apps" in path.parts:
            assert "shared/paper" not in path.read_text(), path


def test_a_second_build_at_once_never_sees_a_missing_api_page() -> None:
    # test workers may build the site at the same time: conf.py rewrites docs/api while the
    # other build reads it, so a page must never be missing or half-written
    sys.path.insert(0, str(DOCS))
    try:
        import conf
    finally:
        sys.path.remove(str(DOCS))
    expected = {f"{name}.md" for name in conf.public_modules()}
    writer = subprocess.Popen(
        [
            sys.executable,
            "-c",
            f"import sys; sys.path.insert(0, {str(DOCS)!r}); import conf\n"
            "for _ in range(300): conf.write_api_pages()",
        ],
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    seen_incomplete = 0
    while writer.poll() is None:
        pages = {p.name: p for p in (DOCS / "api").glob("*.md")}
        seen_incomplete += not expected <= set(pages)
        seen_incomplete += any(not p.read_text().endswith("```\n") for p in pages.values())
    assert writer.returncode == 0
    assert seen_incomplete == 0
