#!/usr/bin/env bash
# Configures build-asan/ (clang, AddressSanitizer + UndefinedBehaviorSanitizer, the library
# instrumented for libFuzzer) and builds the given targets (all when none): the test suite
# of scripts/sanitize.sh and the fuzzer of scripts/fuzz.sh share this one build.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh fuzz   # clang-14, libFuzzer and the sanitizer runtimes
# -O1 -g1 for the library: the sanitizers need no more optimisation than that and line
# tables are enough for their stack traces. The tests' own code at -O0 (BLOCKSIM_TEST_OPT):
# under the sanitizers it compiles in half the time of -O1.
# Debian's own SUNDIALS (BLOCKSIM_SUNDIALS=system): the plain suite runs on the optimised
# build, so the whole suite passes with both libraries.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" \
      -DCMAKE_CXX_COMPILER=clang++-14 -DBLOCKSIM_SUNDIALS=system -DBLOCKSIM_FUZZ=ON -DBLOCKSIM_TEST_OPT=-O0 -DBLOCKSIM_BUILD_BENCH=OFF \
      > build-asan.log 2>&1 || { cat build-asan.log; exit 1; }
targets=()
for t in "$@"; do targets+=(--target "$t"); done
cmake --build build-asan -j"$(nproc)" "${targets[@]}" >> build-asan.log 2>&1 || { tail -50 build-asan.log; exit 1; }
