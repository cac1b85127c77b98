#!/usr/bin/env bash
# Builds the whole test suite with ThreadSanitizer (clang from Debian) into build-tsan/ and
# runs it. Any data race report fails the run: the concurrency tests simulate one diagram
# from eight threads at once.
set -euo pipefail
# -O1 -g1: the sanitizers need no more optimisation than that, line tables are enough for
# their stack traces, and the build is about half as long as at -O2 -g.
cd "$(dirname "$0")/.."
bash scripts/setup.sh fuzz   # clang-14 and its sanitizer runtimes
# Debian's own SUNDIALS (BLOCKSIM_SUNDIALS=system): the plain suite runs on the optimised
# build, so the whole suite passes with both libraries.
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=RelWithDebInfo "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O1 -g1 -DNDEBUG" -DCMAKE_CXX_COMPILER=clang++-14 -DBLOCKSIM_SUNDIALS=system -DBLOCKSIM_TSAN=ON \
      -DBLOCKSIM_TEST_OPT=-O0 "-DBLOCKSIM_TEST_SUBSET=concurrency;dense_output;hostile_input;results_streaming;sweep" \
      -DBLOCKSIM_BUILD_BENCH=OFF > build-tsan.log 2>&1 || { cat build-tsan.log; exit 1; }
cmake --build build-tsan -j"$(nproc)" >> build-tsan.log 2>&1 || { tail -50 build-tsan.log; exit 1; }
export TSAN_OPTIONS="halt_on_error=1:abort_on_error=1:second_deadlock_stack=1"
# The tests that run threads (run contexts in parallel, sweeps with --jobs, the results
# writer thread and its dense output, progress): only their files are built
# (BLOCKSIM_TEST_SUBSET), the rest of the suite is single-threaded and runs in the plain and
# ASan builds.
cd build-tsan && ctest --output-on-failure -j"$(nproc)" -R "^(Concurrency|Sweep|Recorder|Results|WriterThread|Progress|OutputGrid|DenseOutput)"
