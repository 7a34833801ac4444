"""Sphinx configuration of the motionforce documentation (MyST Markdown + autodoc).

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (``pip install ".[docs]"``).
The API reference pages (``docs/api/*.md``) are generated here, one per public module of
the installed package (no name part starting with ``_``), so a new module is documented
without editing the docs, and a docstring that does not render fails the build (``-W``).
"""

from __future__ import annotations

import importlib
import pkgutil
from pathlib import Path

import motionforce

project = "motionforce"
author = "motionforce developers"
release = motionforce.__version__
version = release

extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.napoleon", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3
autodoc_member_order = "bysource"
# only what each module defines (re-exports are documented where they are defined, once)
autodoc_default_options = {"members": True, "show-inheritance": True, "ignore-module-all": True}
autodoc_typehints = "description"
napoleon_google_docstring = True
napoleon_numpy_docstring = False
# an unqualified name in a docstring (``:class:`Robot```) that matches several documented
# objects resolves to one of them; only that ambiguity is tolerated (a reference that
# resolves to nothing, or a docstring that does not render, still fails -W)
suppress_warnings = ["ref.python"]
html_theme = "furo"
html_title = f"motionforce {release}"
html_static_path: list[str] = []


def public_modules() -> list[str]:
    """Every importable public module of the package, sorted (``motionforce`` first)."""
    names = ["motionforce"]
    for info in pkgutil.walk_packages(motionforce.__path__, "motionforce."):
        if any(part.startswith("_") for part in info.name.split(".")):
            continue
        importlib.import_module(info.name)
        names.append(info.name)
    return sorted(names, key=lambda n: (n != "motionforce", n))


def write_api_pages() -> None:
    """Write ``docs/api/NAME.md`` (an ``automodule`` page) for each public module."""
    out = Path(__file__).parent / "api"
    out.mkdir(exist_ok=True)
    for stale in out.glob("*.md"):
        stale.unlink()
    for name in public_modules():
        text = f"# `{name}`\n\n```{{eval-rst}}\n.. automodule:: {name}\n```\n"
        (out / f"{name}.md").write_text(text, encoding="utf-8")


write_api_pages()  # before Sphinx looks for the source files
