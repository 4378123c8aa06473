#!/usr/bin/env bash
# Runs every fuzz target for RUNS executions (default 10^6) from the seeds in seeds/,
# two at a time, logging to logs/<target>.log. Needs a nightly toolchain and cargo-fuzz:
#   cargo +nightly install cargo-fuzz && fuzz/run-all.sh
set -uo pipefail
cd "$(dirname "$0")"
RUNS="${RUNS:-1000000}"
mkdir -p logs corpus
run() {
  local t=$1
  mkdir -p "corpus/$t"
  cargo +nightly fuzz run -O "$t" "corpus/$t" "seeds/$t" -- -runs="$RUNS" -max_len=65536 -timeout=10 -rss_limit_mb=2048 > "logs/$t.log" 2>&1
  echo "$t exit $? $(grep -E '^#[0-9]+.*(DONE|pulse)' "logs/$t.log" | tail -1)"
}
for pair in "model structure" "uff op4" "records mat" "state_space"; do
  for t in $pair; do run "$t" & done
  wait
done
