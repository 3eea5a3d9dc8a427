#!/usr/bin/env bash
# The issue-11 workloads as whole processes: best wall time of 3 (with that run's user and
# system CPU seconds) per workload and binary, on the specs of ../shared/bench/ plus the
# copies the README's Performance table names (W5 under min-norm and centroid, W1 with the
# poses table). Also `query --top 5` on the q1m lake and the W3 optimisation (md5 of its
# best.toml). Usage: benches/workloads.sh BIN [BIN ...]   (e.g. target/release/cdpr)
set -euo pipefail
BENCH=${CDPR_BENCH_SPECS:-$(cd "$(dirname "$0")/.." && pwd)/../shared/bench}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
cp "$BENCH"/{w1,w2,w5,q1m}.toml "$W"/
for p in min-norm centroid; do
  sed "s/^name = \"w5\"/name = \"w5_$p\"/" "$BENCH/w5.toml" > "$W/w5_$p.toml"
  printf '[analysis]\ntension_policy = "%s"\n' "$p" >> "$W/w5_$p.toml"
done
sed 's/^name = "w1"/name = "w1p"/' "$BENCH/w1.toml" > "$W/w1p.toml"
printf '[output]\nposes = true\n' >> "$W/w1p.toml"
best() {
  local b=1e9 bl="" line w
  for _ in 1 2 3; do
    /usr/bin/time -o "$W/t" -f "%e %U %S" "$@" > /dev/null 2>&1 || { echo "FAILED: $*" >&2; exit 1; }
    line=$(tail -1 "$W/t"); w=${line%% *}
    if awk -v w="$w" -v b="$b" 'BEGIN { exit !(w < b) }'; then b=$w; bl=$line; fi
  done
  echo "$bl"
}
uptime
echo "workload binary wall_s user_s sys_s"
for bin in "$@"; do
  n=$(basename "$bin")
  for w in w1 w2 w5 w5_min-norm w5_centroid w1p q1m; do
    echo "$w $n $(best "$bin" sweep "$W/$w.toml" --out "$W/lake" --quiet --overwrite)"
  done
  echo "query_top5_q1m $n $(best "$bin" query "$W/lake/q1m" --top 5)"
  rm -rf "$W/opt"
  /usr/bin/time -o "$W/t" -f "%e %U %S" "$bin" optimize \
    "$ROOT/sweeps/thesis/optimize/opt_circle3_area.toml" --out "$W/opt" --threads 2 --quiet > /dev/null 2>&1
  echo "w3 $n $(tail -1 "$W/t") best.toml md5 $(md5sum "$W"/opt/*/optimize/best.toml | cut -c1-12)"
done
uptime
