#!/usr/bin/env bash
# Builds the whole test suite with AddressSanitizer + UndefinedBehaviorSanitizer into
# build-asan/ (scripts/asan_build.sh) and runs it. Any report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/asan_build.sh
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd build-asan && ctest --output-on-failure -j"$(nproc)"
