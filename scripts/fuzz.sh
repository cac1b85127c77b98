#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs them: the diagram loader
# first over the regression corpus tests/fuzz_corpus/ (every input that ever crashed it),
# then for SECONDS seconds (default 60) seeded with diagrams/, tests/bad_diagrams/ and
# fuzz/seeds/ (multi-file inputs: see fuzz/diagram_fuzzer.cpp), with the dictionary
# fuzz/diagram.dict; then the URDF reader (seeded with the shipped arms) and the sweep-spec
# parser (seeded with sweeps/) for a third of SECONDS each, their regressions first
# (tests/fuzz_corpus/urdf-*, sweep-*). A crash is written to tests/fuzz_corpus/ -- commit
# it with the fix. The fuzzers are built in build-asan/ (scripts/asan_build.sh), with the
# sanitizer test suite when that ran first.
set -euo pipefail
cd "$(dirname "$0")/.."
SECONDS_TO_RUN="${1:-60}"
# urdfdom leaks on some files it refuses (fuzz/lsan.supp): a diagram may name a URDF too.
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp"
bash scripts/asan_build.sh diagram_fuzzer urdf_fuzzer sweep_spec_fuzzer
FUZZER=build-asan/fuzz/diagram_fuzzer
mkdir -p build-asan/fuzz-logs
shopt -s nullglob
regressions=(tests/fuzz_corpus/crash-* tests/fuzz_corpus/timeout-* tests/fuzz_corpus/leak-* tests/fuzz_corpus/oom-* tests/fuzz_corpus/regression-*)
if [ ${#regressions[@]} -gt 0 ]; then
  "$FUZZER" "${regressions[@]}" > build-asan/fuzz-logs/regressions.log 2>&1 || { tail -40 build-asan/fuzz-logs/regressions.log; exit 1; }
  echo "fuzz: ${#regressions[@]} regression input(s) pass"
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$FUZZER" "$work" diagrams diagrams/stiff tests/bad_diagrams fuzz/seeds -dict=fuzz/diagram.dict -max_total_time="$SECONDS_TO_RUN" -max_len=8192 -timeout=10 \
    -rss_limit_mb=2048 -artifact_prefix=tests/fuzz_corpus/ -print_final_stats=1 > build-asan/fuzz-logs/fuzz.log 2>&1 \
  || { tail -60 build-asan/fuzz-logs/fuzz.log; echo "fuzz: FAILED, the input is in tests/fuzz_corpus/"; exit 1; }
grep -E "stat::number_of_executed_units|cov:" build-asan/fuzz-logs/fuzz.log | tail -2
echo "fuzz: no crash in ${SECONDS_TO_RUN} s"

# The URDF reader and the sweep-spec parser: their own regressions, then a share of the time.
SHARE=$(( SECONDS_TO_RUN / 3 > 5 ? SECONDS_TO_RUN / 3 : 5 ))
for target in urdf sweep; do
  case $target in
    urdf) exe=build-asan/fuzz/urdf_fuzzer; seeds=(diagrams/arms) ;;
    sweep) exe=build-asan/fuzz/sweep_spec_fuzzer; seeds=(sweeps) ;;
  esac
  old=(tests/fuzz_corpus/"$target"-*)
  if [ ${#old[@]} -gt 0 ]; then
    "$exe" "${old[@]}" > "build-asan/fuzz-logs/$target-regressions.log" 2>&1 || { tail -40 "build-asan/fuzz-logs/$target-regressions.log"; exit 1; }
  fi
  w=$(mktemp -d)
  "$exe" "$w" "${seeds[@]}" -max_total_time="$SHARE" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="tests/fuzz_corpus/$target-" -print_final_stats=1 > "build-asan/fuzz-logs/$target.log" 2>&1 \
    || { tail -60 "build-asan/fuzz-logs/$target.log"; rm -rf "$w"; echo "fuzz ($target): FAILED, the input is in tests/fuzz_corpus/"; exit 1; }
  rm -rf "$w"
  grep -E "stat::number_of_executed_units" "build-asan/fuzz-logs/$target.log" | tail -1
  echo "fuzz ($target): no crash in $SHARE s"
done

