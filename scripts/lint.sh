#!/usr/bin/env bash
# The checks CI makes on the code itself: every C++ file formatted as .clang-format says,
# and clang-tidy's checks of .clang-tidy clean on the library, the program and the
# benchmark (the tests are left to the compilers' warnings and the sanitizers). clang-tidy
# reads the compile commands of build-lint/, configured (not built) without precompiled
# headers: GCC's precompiled headers are not clang's.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh lint > /dev/null
bash scripts/format.sh --check
cmake -S . -B build-lint -DCMAKE_BUILD_TYPE=Release -DCMAKE_DISABLE_PRECOMPILE_HEADERS=ON > build-lint.log 2>&1 ||
  { cat build-lint.log; exit 1; }
mapfile -t files < <(git ls-files 'framework/*.cpp' 'blocks/*.cpp' 'app/*.cpp' 'bench/*.cpp' 'python/src/*.cpp')
log=$(mktemp)
if ! printf '%s\n' "${files[@]}" | xargs -P"$(nproc)" -n4 clang-tidy -p build-lint --quiet > "$log" 2>&1; then
  grep -E "(warning|error):" "$log" | sort -u >&2 || cat "$log" >&2
  echo "lint: clang-tidy found the problems above (.clang-tidy lists the checks)" >&2
  exit 1
fi
echo "lint: clang-tidy clean on ${#files[@]} files"
