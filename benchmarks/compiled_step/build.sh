#!/usr/bin/env bash
# Build the compiled-step prototype (cstep.cpp) against the headers and libraries that the
# `pin` wheel ships (its cmeel prefix). Eigen's headers come from the `cmeel-eigen` wheel,
# installed into ./deps if missing. About 25 s and 1.5 GB of memory with g++ 12.
# Usage: PYTHON=/path/to/venv/bin/python bash build.sh
set -euo pipefail
cd "$(dirname "$0")"
PY=${PYTHON:-python3}
P=$("$PY" -c "import pathlib, pinocchio; print(pathlib.Path(pinocchio.__file__).resolve().parents[4])")
EIG="$P/include/eigen3"
if [ ! -d "$EIG" ]; then
  "$PY" -m pip install -q --no-deps --target deps "cmeel-eigen==3.4.1"
  EIG="$PWD/deps/cmeel.prefix/include/eigen3"
fi
PYINC=$("$PY" -c "import sysconfig; print(sysconfig.get_paths()['include'])")
NPINC=$("$PY" -c "import numpy; print(numpy.get_include())")
EXT=$("$PY" -c "import sysconfig; print(sysconfig.get_config_var('EXT_SUFFIX'))")
PYVER=$("$PY" -c "import sys; print(f'{sys.version_info[0]}{sys.version_info[1]}')")
# the -D flags are those of Pinocchio's exported cmake targets: they fix the layout of Model
g++ -std=c++17 -O3 -DNDEBUG -fPIC -shared -fvisibility=hidden \
  -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM -DPINOCCHIO_WITH_COLLISION \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -I"$P/include" -I"$EIG" -I"$PYINC" -I"$NPINC" \
  cstep.cpp -o "cstep$EXT" \
  -L"$P/lib" -lpinocchio_default -leigenpy "-lboost_python$PYVER" -Wl,-rpath,"$P/lib"
echo "built $(pwd)/cstep$EXT"
