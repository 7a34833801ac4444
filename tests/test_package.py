"""The public API: every name a module exports exists, and the package imports light."""

from __future__ import annotations

import importlib
import importlib.util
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


def _exported(module: object, package: str, name: str) -> bool:
    """``name`` is an attribute, or a submodule (``from package import *`` imports it)."""
    if hasattr(module, name):
        return True
    return hasattr(module, "__path__") and importlib.util.find_spec(f"{package}.{name}") is not None


@pytest.mark.parametrize("name", MODULES)
def test_every_exported_name_exists(name: str) -> None:
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not _exported(module, name, n)]
    assert missing == [], f"{name}.__all__ lists missing names {missing}"


def test_errors_all_lists_every_error_and_warning_class() -> None:
    from motionforce import errors

    defined = {
        n
        for n, obj in vars(errors).items()
        if isinstance(obj, type)
        and issubclass(obj, (errors.MotionForceError, errors.MotionForceWarning))
        and obj.__module__ == errors.__name__
    }
    assert set(errors.__all__) == defined
    assert len(errors.__all__) == len(defined)  # no duplicates
    assert errors.SimulationOptionError.__name__ in errors.__all__


def test_top_level_names_are_unchanged_by_the_module_splits() -> None:
    from motionforce import control_output, log, simulation

    assert motionforce.SimulationLog is log.SimulationLog
    assert motionforce.ControlOutput is control_output.ControlOutput
    assert motionforce.Simulator is simulation.Simulator
    assert not hasattr(simulation, "SimulationLog") or "SimulationLog" not in simulation.__all__


def test_importing_the_package_does_not_import_meshcat_or_matplotlib() -> None:
    code = (
        "import sys, motionforce; "
        "print(sorted(m for m in ('meshcat', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
