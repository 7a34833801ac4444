"""Build of the optional compiled control step ``motionforce._cstep``.

Everything else is declared in ``pyproject.toml``. The extension is compiled against the
headers and libraries of the ``pin`` wheel in the build environment (its cmeel prefix); it
is optional: without a C++ compiler (or on any build error) the package installs without
it and the controller uses its Python step, which is the reference implementation.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from setuptools import Extension, setup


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
    if not (include / "pinocchio").is_dir() or not eigen.is_dir():
        return []
    py = f"{sys.version_info[0]}{sys.version_info[1]}"
    return [
        Extension(
            "motionforce._cstep",
            ["motionforce/_ext/cstep.cpp"],
            depends=["motionforce/_ext/kernel.hpp", "motionforce/_ext/constraints.hpp"],
            include_dirs=[str(include), str(eigen), numpy.get_include()],
            library_dirs=[str(prefix / "lib")],
            libraries=["pinocchio_default", "eigenpy", f"boost_python{py}"],
            define_macros=[
                ("NDEBUG", None),
                ("PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION", None),
                ("PINOCCHIO_WITH_URDFDOM", None),
                ("PINOCCHIO_WITH_COLLISION", None),
                # these fix the layout of pinocchio::Model: they must match the pin build
                ("BOOST_MPL_LIMIT_LIST_SIZE", "30"),
                ("BOOST_MPL_LIMIT_VECTOR_SIZE", "30"),
                ("BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS", None),
                ("BOOST_FUSION_INVOKE_MAX_ARITY", "12"),
                ("MOTIONFORCE_PIN_VERSION", f'"{pinocchio.__version__}"'),
            ],
            extra_compile_args=["-std=c++17", "-O3", "-g0", "-fvisibility=hidden", "-w"],
            language="c++",
            optional=True,
        )
    ]


setup(ext_modules=_extensions())
