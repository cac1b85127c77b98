#!/usr/bin/env bash
# Builds the libFuzzer target with clang (ASan + UBSan) and runs it: first over the
# regression corpus tests/fuzz_corpus/ (every input that ever crashed it), then for
# SECONDS seconds (default 60) seeded with diagrams/, tests/bad_diagrams/ and fuzz/seeds/
# (multi-file inputs: see fuzz/diagram_fuzzer.cpp), with the dictionary fuzz/diagram.dict.
# A crash is written to tests/fuzz_corpus/ -- commit it with the fix.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_TO_RUN="${1:-60}"
bash scripts/setup.sh fuzz
command -v clang++-14 > /dev/null || { echo "fuzz: needs clang-14 and libfuzzer-14-dev (apt-get install clang-14 libfuzzer-14-dev)"; exit 1; }
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++-14 -DBLOCKSIM_FUZZ=ON \
      -DBLOCKSIM_BUILD_TESTS=OFF -DBLOCKSIM_BUILD_BENCH=OFF > build-fuzz.log 2>&1 || { cat build-fuzz.log; exit 1; }
cmake --build build-fuzz -j"$(nproc)" --target diagram_fuzzer >> build-fuzz.log 2>&1 || { tail -40 build-fuzz.log; exit 1; }
FUZZER=build-fuzz/fuzz/diagram_fuzzer
shopt -s nullglob
regressions=(tests/fuzz_corpus/crash-* tests/fuzz_corpus/timeout-* tests/fuzz_corpus/leak-* tests/fuzz_corpus/oom-* tests/fuzz_corpus/regression-*)
if [ ${#regressions[@]} -gt 0 ]; then
  "$FUZZER" "${regressions[@]}" > build-fuzz/regressions.log 2>&1 || { tail -40 build-fuzz/regressions.log; exit 1; }
  echo "fuzz: ${#regressions[@]} regression input(s) pass"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$FUZZER" "$work" diagrams diagrams/stiff tests/bad_diagrams fuzz/seeds -dict=fuzz/diagram.dict -max_total_time="$SECONDS_TO_RUN" -max_len=8192 -timeout=10 \
    -rss_limit_mb=2048 -artifact_prefix=tests/fuzz_corpus/ -print_final_stats=1 > build-fuzz/fuzz.log 2>&1 \
  || { tail -60 build-fuzz/fuzz.log; echo "fuzz: FAILED, the input is in tests/fuzz_corpus/"; exit 1; }
grep -E "stat::number_of_executed_units|cov:" build-fuzz/fuzz.log | tail -2
echo "fuzz: no crash in ${SECONDS_TO_RUN} s"
