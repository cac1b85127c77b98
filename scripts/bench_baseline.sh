#!/usr/bin/env bash
# Builds the blocksim program against Debian's own SUNDIALS (-DBLOCKSIM_SUNDIALS=system)
# into build-system/, for the benchmark's comparison of the two libraries:
#   ./build/bench/blocksim_bench --section 11 --baseline build-system/blocksim
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-system -DCMAKE_BUILD_TYPE=Release -DBLOCKSIM_SUNDIALS=system -DBLOCKSIM_BUILD_TESTS=OFF \
      -DBLOCKSIM_BUILD_BENCH=OFF > build-system.log 2>&1 || { cat build-system.log; exit 1; }
cmake --build build-system -j"$(nproc)" --target blocksim >> build-system.log 2>&1 || { tail -50 build-system.log; exit 1; }
echo "bench baseline: build-system/blocksim (Debian's SUNDIALS)"
