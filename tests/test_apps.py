"""The layout of issue 10: the library core never imports the applications.

``motionforce/apps/`` (the paper reproduction, the worked examples' runner, the command
line) builds on the core; no module outside it imports it (``motionforce/__main__.py``,
the ``python -m motionforce`` entry point, is the one exception), and no core module is
longer than 800 lines.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import motionforce

PACKAGE = Path(motionforce.__file__).resolve().parent
ENTRY_POINT = PACKAGE / "__main__.py"


def _core_modules() -> list[Path]:
    return sorted(
        p for p in PACKAGE.rglob("*.py") if (PACKAGE / "apps") not in p.parents and p != ENTRY_POINT
    )


def _imported_modules(path: Path) -> set[str]:
    """Absolute names of everything ``path`` imports (relative imports resolved)."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    package = parts[:-1]  # the package a relative import of level 1 starts from
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join([*base, *([node.module] if node.module else [])])
            else:
                module = node.module or ""
            names.add(module)
            names.update(f"{module}.{alias.name}" for alias in node.names)
    return names


def test_the_core_never_imports_the_apps() -> None:
    offenders = {
        str(p.relative_to(PACKAGE)): sorted(
            n
            for n in _imported_modules(p)
            if n == "motionforce.apps" or n.startswith("motionforce.apps.")
        )
        for p in _core_modules()
    }
    assert {k: v for k, v in offenders.items() if v} == {}


def test_the_import_graph_check_sees_relative_imports() -> None:
    # the check above resolves "from .apps import x" and "from ..apps.cli import y"
    assert "motionforce.apps.cli" in _imported_modules(ENTRY_POINT)
    names = _imported_modules(PACKAGE / "apps" / "paper" / "measure.py")
    assert {"motionforce.analysis", "motionforce.apps.paper.build"} <= names


def test_importing_the_library_loads_no_app() -> None:
    code = (
        "import sys, motionforce, motionforce.analysis, motionforce.plots; "
        "print(sorted(m for m in sys.modules if m.startswith('motionforce.apps')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_no_core_module_is_over_800_lines() -> None:
    lengths = {
        str(p.relative_to(PACKAGE)): len(p.read_text().splitlines()) for p in _core_modules()
    }
    assert {k: n for k, n in lengths.items() if n > 800} == {}
