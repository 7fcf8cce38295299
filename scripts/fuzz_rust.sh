#!/usr/bin/env bash
# Long fuzz run of the Rust core (issue 14): every property of crates/navinterp-core/tests/proptest_fuzz.rs
# in release mode, batch after batch (each batch a fresh random seed) until it has run for
# FUZZ_SECONDS (default 60) per property; prints the executions, time and result per property.
#   bash scripts/fuzz_rust.sh                 # ~11 minutes, 60 s per property
#   FUZZ_SECONDS=5 bash scripts/fuzz_rust.sh  # a quick look
# A failure prints proptest's minimal failing input and stops with exit 1.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${FUZZ_SECONDS:-60}
batch=${FUZZ_BATCH:-5000}
cargo test -q -p navinterp-core --release --test proptest_fuzz --no-run 2>/dev/null
mapfile -t props < <(cargo test -q -p navinterp-core --release --test proptest_fuzz -- --list 2>/dev/null | sed -n 's/: test$//p')
total_cases=0
total_s=0
printf '%-48s %12s %8s %s\n' property executions seconds result
for p in "${props[@]}"; do
  start=$(date +%s.%N)
  runs=0
  while :; do
    if ! out=$(PROPTEST_CASES=$batch cargo test -q -p navinterp-core --release --test proptest_fuzz -- --exact "$p" \
               --test-threads=1 2>&1); then
      echo "$out" | grep -E "minimal failing input|Test failed|panicked" -A3 || echo "$out"
      printf '%-48s %12d %8s %s\n' "$p" "$runs" "-" FAILED
      exit 1
    fi
    runs=$((runs + batch))
    el=$(echo "$(date +%s.%N) - $start" | bc)
    if (( $(echo "$el >= $seconds" | bc) )); then break; fi
  done
  printf '%-48s %12d %8.1f %s\n' "$p" "$runs" "$el" ok
  total_cases=$((total_cases + runs))
  total_s=$(echo "$total_s + $el" | bc)
done
printf '%-48s %12d %8.1f %s\n' total "$total_cases" "$total_s" "0 failures"
