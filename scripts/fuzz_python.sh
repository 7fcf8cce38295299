#!/usr/bin/env bash
# Long fuzz run of the Python side (issue 14): every hypothesis target of tests/test_fuzz.py (each
# reader on mutated and on arbitrary input, and `interpolate` with every method), batch after batch
# (each batch new random examples) until it has run for FUZZ_SECONDS (default 600) per target;
# prints the examples, time and result per target. Runs against the installed navinterp.
#   bash scripts/fuzz_python.sh                    # 10 minutes per target
#   FUZZ_SECONDS=20 bash scripts/fuzz_python.sh    # a quick look
#   bash scripts/fuzz_python.sh 'tests/test_fuzz.py::test_interpolate_fuzz'   # only the targets named
# A failure prints hypothesis's falsifying example and stops with exit 1.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-600}
batch=${FUZZ_BATCH:-1000}
if (( $# )); then
  targets=("$@")
else
  mapfile -t targets < <(python -m pytest -q --collect-only -p no:cacheprovider tests/test_fuzz.py 2>/dev/null \
                         | grep -E '::test_(reader_fuzz|interpolate_fuzz)')
fi
total=0
total_s=0
printf '%-64s %10s %8s %s\n' target examples seconds result
for t in "${targets[@]}"; do
  start=$(date +%s.%N)
  runs=0
  # test_interpolate_fuzz draws 3 × NAVINTERP_FUZZ_EXAMPLES per batch
  per=$batch; [[ $t == *interpolate_fuzz* ]] && per=$((batch * 3))
  while :; do
    if ! out=$(NAVINTERP_FUZZ_EXAMPLES=$batch NAVINTERP_FUZZ_RANDOM=1 python -m pytest -q -x -p no:cacheprovider "$t" 2>&1); then
      echo "$out" | tail -40
      printf '%-64s %10d %8s %s\n' "$t" "$runs" "-" FAILED
      exit 1
    fi
    runs=$((runs + per))
    el=$(echo "$(date +%s.%N) - $start" | bc)
    if (( $(echo "$el >= $seconds" | bc) )); then break; fi
  done
  printf '%-64s %10d %8.1f %s\n' "$t" "$runs" "$el" ok
  total=$((total + runs))
  total_s=$(echo "$total_s + $el" | bc)
done
printf '%-64s %10d %8.1f %s\n' total "$total" "$total_s" "0 failures"
