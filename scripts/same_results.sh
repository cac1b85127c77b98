#!/usr/bin/env bash
# Checks that two blocksim programs give the same results, byte for byte: every shipped
# diagram's signals.csv (and stats.json without its timings and memory), its DOT drawing, and a small
# sweep's summary. A refactor that changes no behaviour passes it.
#
#   scripts/same_results.sh OLD_BLOCKSIM NEW_BLOCKSIM
#
# For a commit: git worktree add /tmp/old <commit> && cmake -S /tmp/old -B /tmp/old/b &&
# cmake --build /tmp/old/b --target blocksim, then pass /tmp/old/b/blocksim.
set -euo pipefail
if [[ $# -ne 2 || ! -x $1 || ! -x $2 ]]; then
  echo "usage: $0 OLD_BLOCKSIM NEW_BLOCKSIM (two blocksim programs)" >&2
  exit 2
fi
old=$(realpath "$1") new=$(realpath "$2")
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
differ=0 compared=0
same() {  # same FILE_A FILE_B WHAT
  compared=$((compared + 1))
  if ! cmp -s "$1" "$2"; then
    echo "DIFFERENT: $3" >&2
    differ=$((differ + 1))
  fi
}
# stats.json without what differs from run to run (wall times, dates, the program's path).
stable_stats() { python3 -c 'import json,sys
d=json.load(open(sys.argv[1]))
def strip(o):
    if isinstance(o,dict): return {k:strip(v) for k,v in o.items() if "wall" not in k and "time_s" not in k and "memory" not in k and k not in ("started","finished","host","pid")}
    if isinstance(o,list): return [strip(v) for v in o]
    return o
print(json.dumps(strip(d),sort_keys=True,indent=1))' "$1"; }
for d in diagrams/*.json; do
  name=$(basename "$d" .json)
  for which in old new; do
    prog=$old; [[ $which == new ]] && prog=$new
    "$prog" run "$d" --out "$work/$which/$name" --quiet > /dev/null 2>&1 || true
    "$prog" draw "$d" --out "$work/$which/$name.dot" > /dev/null 2>&1 || true
  done
  same "$work/old/$name/signals.csv" "$work/new/$name/signals.csv" "$name signals.csv"
  same <(stable_stats "$work/old/$name/stats.json") <(stable_stats "$work/new/$name/stats.json") "$name stats.json"
  same "$work/old/$name.dot" "$work/new/$name.dot" "$name drawing"
done
for which in old new; do
  prog=$old; [[ $which == new ]] && prog=$new
  "$prog" sweep diagrams/mass_spring_damper_pd.json --grid kp.k=10,20,40 --out "$work/$which/sweep" --jobs 1 --quiet \
    > /dev/null 2>&1 || true
done
same "$work/old/sweep/summary.csv" "$work/new/sweep/summary.csv" "sweep summary.csv"
echo "same_results: $compared files compared, $differ different"
[[ $differ -eq 0 ]]
