"""The public names of motionforce.constraints."""

from __future__ import annotations

import importlib

import motionforce.constraints as constraints

MODULES = ["base", "plane", "sphere", "cylinder", "circle", "orientation", "stack", "motion"]
MODULES += ["moving", "function", "check", "symbolic"]


def test_all_names_exist() -> None:
    assert all(hasattr(constraints, name) for name in constraints.__all__)


def test_every_module_export_is_re_exported() -> None:
    exported = set(constraints.__all__)
    for module in MODULES:
        names = importlib.import_module(f"motionforce.constraints.{module}").__all__
        assert set(names) <= exported, (module, set(names) - exported)


def test_design_names_are_public() -> None:
    design = {"Plane", "Sphere", "Cylinder", "Circle", "Stack", "Moving", "FunctionConstraint"}
    assert design <= set(constraints.__all__)
