"""Sphinx configuration of the motionforce documentation (MyST Markdown + autodoc).

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (``pip install ".[docs]"``).
The API reference pages (``docs/api/*.md``) are generated here, one per public module of
the installed package (no name part starting with ``_``), so a new module is documented
without editing the docs, and a docstring that does not render fails the build (``-W``).
"""

from __future__ import annotations

import importlib
import os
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
    """Write ``docs/api/NAME.md`` (an ``automodule`` page) for each public module, and
    remove the pages of modules that are gone.

    Each page is replaced atomically (written to a temporary file, then renamed) and only
    stale pages are removed, so two builds at once (test workers) never see a missing or
    half-written page.
    """
    out = Path(__file__).parent / "api"
    out.mkdir(exist_ok=True)
    pages = {f"{name}.md": name for name in public_modules()}
    for stale in out.glob("*.md"):
        if stale.name not in pages:
            stale.unlink(missing_ok=True)
    for page, name in pages.items():
        text = f"# `{name}`\n\n```{{eval-rst}}\n.. automodule:: {name}\n```\n"
        target = out / page
        if target.is_file() and target.read_text(encoding="utf-8") == text:
            continue  # unchanged: not rewritten (Sphinx's incremental build keeps it)
        tmp = out / f".{page}.{os.getpid()}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, target)


write_api_pages()  # before Sphinx looks for the source files
