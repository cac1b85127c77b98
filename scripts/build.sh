#!/usr/bin/env bash
# Configures and builds blocksim into build/ (Release). Extra arguments go to cmake.
#
#   build.sh         everything: the program, the plugins' examples, the tests, the
#                    benchmarks and the Python module
#   build.sh main    the blocksim program only (what the main job runs)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${1:-}" = "main" ]; then
  shift
  parts=(-DBLOCKSIM_BUILD_TESTS=OFF -DBLOCKSIM_BUILD_BENCH=OFF -DBLOCKSIM_PYTHON=OFF)
  targets=(--target blocksim)
else
  # Said each time: a tree configured by `build.sh main` has them off in its cache.
  parts=(-DBLOCKSIM_BUILD_TESTS=ON -DBLOCKSIM_BUILD_BENCH=ON -DBLOCKSIM_PYTHON=ON)
  targets=()
fi
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release "${parts[@]}" "$@" > build.log 2>&1 || { cat build.log; exit 1; }
cmake --build build -j"$(nproc)" "${targets[@]}" >> build.log 2>&1 || { tail -50 build.log; exit 1; }
echo "build: ok (log in build.log)"
