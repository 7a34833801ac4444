"""Build of the optional compiled kernel ``motionforce._cstep`` (issue 11).

Everything else is declared in ``pyproject.toml``. The extension is compiled against the
headers and libraries of the ``pin`` wheel in the build environment (its cmeel prefix),
because it receives the controller's ``pinocchio.Model`` from Python as the C++ object:
the layout of that object depends on compile definitions (Boost.MPL container limits for
the joint variant, explicit template instantiation) that the ``pin`` build chose. They are
not written here: they are read from the wheel's own CMake package
(``lib/cmake/pinocchio/pinocchioTargets.cmake``, the ``INTERFACE_COMPILE_DEFINITIONS`` of
``pinocchio_headers`` and ``pinocchio_default``), so they match the build by construction.

The extension is optional: without a C++ compiler, without those files, or on any build
error the package installs without it and the controller runs its Python law, which is the
reference implementation (``motionforce._compiled`` says why, once, at the first use).
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from setuptools import Extension, setup

_TARGETS = ("pinocchio::pinocchio_headers", "pinocchio::pinocchio_default")


def _pin_definitions(prefix: Path) -> list[tuple[str, str | None]] | None:
    """The compile definitions the ``pin`` wheel exports for its C++ users, or None."""
    path = prefix / "lib" / "cmake" / "pinocchio" / "pinocchioTargets.cmake"
    try:
        text = path.read_text()
    except OSError:
        return None
    out: list[tuple[str, str | None]] = []
    for target in _TARGETS:
        block = re.search(
            rf"set_target_properties\({re.escape(target)} PROPERTIES(.*?)\n\)", text, re.S
        )
        if block is None:
            return None
        defs = re.search(r'INTERFACE_COMPILE_DEFINITIONS "([^"]*)"', block.group(1))
        for item in defs.group(1).split(";") if defs else []:
            if not item or item.startswith("\\$<") or item.startswith("$<"):
                continue  # a generator expression (another package's definitions)
            name, _, value = item.partition("=")
            out.append((name, value or None))
    return out


def _extensions() -> list[Extension]:
    if os.environ.get("MOTIONFORCE_NO_COMPILED"):
        return []
    try:
        import numpy
        import pinocchio
    except ImportError:  # pragma: no cover - pin and numpy are build requirements
        return []
    prefix = Path(pinocchio.__file__).resolve().parents[4]  # .../cmeel.prefix
    include = prefix / "include"
    eigen = include / "eigen3"
    defs = _pin_definitions(prefix)
    if not (include / "pinocchio").is_dir() or not eigen.is_dir() or defs is None:
        print(
            "motionforce: no pin C++ headers / CMake package found: the compiled kernel "
            "is not built (the Python law runs)",
            file=sys.stderr,
        )
        return []
    py = f"{sys.version_info[0]}{sys.version_info[1]}"
    return [
        Extension(
            "motionforce._cstep",
            ["motionforce/_ext/cstep.cpp"],
            depends=[
                "motionforce/_ext/kernel.hpp",
                "motionforce/_ext/constraints.hpp",
                "motionforce/_ext/plant.hpp",
                "motionforce/_ext/terms.hpp",
            ],
            include_dirs=[str(include), str(eigen), numpy.get_include()],
            library_dirs=[str(prefix / "lib")],
            libraries=["pinocchio_default", "eigenpy", f"boost_python{py}"],
            define_macros=[
                ("NDEBUG", None),
                *defs,
                ("MOTIONFORCE_PIN_VERSION", f'"{pinocchio.__version__}"'),
            ],
            extra_compile_args=["-std=c++17", "-O3", "-g0", "-fvisibility=hidden", "-w"],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=_extensions())
