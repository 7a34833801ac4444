"""The public API: every name a module exports exists, and the package imports light."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
import sys

import pytest

import motionforce

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(motionforce.__path__, "motionforce.")
    if not m.name.split(".")[-1].startswith("_")
)


@pytest.mark.parametrize("name", MODULES)
def test_every_exported_name_exists(name: str) -> None:
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert missing == [], f"{name}.__all__ lists missing names {missing}"


def test_importing_the_package_does_not_import_meshcat_or_matplotlib() -> None:
    code = (
        "import sys, motionforce; "
        "print(sorted(m for m in ('meshcat', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
