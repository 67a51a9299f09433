#!/bin/sh
# Build and run the Pinocchio side of docs/performance/dynamics.md.
# Needs a venv with `pip install pin cmeel-eigen cmeel-urdfdom-headers` (default /work/venv), g++.
set -e
VENV=${VENV:-/work/venv}
P=$(ls -d "$VENV"/lib/python3*/site-packages)/cmeel.prefix
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../../../.." && pwd)
OUT=${OUT:-/tmp/pinocchio_bench}
g++ -O3 -DNDEBUG -std=c++17 "$HERE/bench.cpp" -o "$OUT" \
  -I"$P/include" -I"$P/include/eigen3" -I"$P/include/urdfdom_headers" -I"$P/include/urdfdom" \
  -DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION -DPINOCCHIO_WITH_URDFDOM \
  -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 \
  -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS -DBOOST_FUSION_INVOKE_MAX_ARITY=12 \
  -L"$P/lib" -lpinocchio_default -lpinocchio_parsers -Wl,-rpath,"$P/lib"
[ -n "$NORUN" ] && exit 0
exec taskset -c 1 "$OUT" "$ROOT"
