#!/usr/bin/env bash
# Instruction counts (valgrind callgrind) of whole `cdpr sweep` processes, 1 thread, on the
# bench specs of ../shared/bench/ coarsened, for each binary side by side. Counts do not
# depend on the machine's load, unlike wall time. Usage: benches/instructions.sh BIN [BIN ...]
set -uo pipefail
BENCH=${CDPR_BENCH_SPECS:-$(cd "$(dirname "$0")/.." && pwd)/../shared/bench}
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
sed 's/^name = "w1"/name = "w1p"/' "$BENCH/w1.toml" > "$W/w1p.toml"
printf '[output]\nposes = true\n' >> "$W/w1p.toml"
echo "workload coarsen binary instructions"
for spec in "$BENCH/w1.toml 4" "$W/w1p.toml 4" "$BENCH/w2.toml 4" "$BENCH/w5.toml 4" \
    "$BENCH/crane3t.toml 8" "$BENCH/ipanema_wirex.toml 3"; do
  read -r file k <<< "$spec"
  for bin in "$@"; do
    rm -rf "$W/lake"
    n=$(valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" sweep "$file" \
        --out "$W/lake" --quiet --threads 1 --coarsen "$k" 2>&1 | sed -n 's/.*Collected : //p')
    echo "$(basename "$file" .toml) $k $bin $n"
  done
done
