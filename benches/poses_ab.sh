#!/usr/bin/env bash
# W1 with the poses table, binaries side by side: N interleaved runs of each binary (so load
# from other processes hits both alike), then per binary the min and median wall and CPU
# (user + sys) seconds, the maximum RSS and the poses files' bytes. The lake goes to
# /dev/shm (tmpfs) so that fsync does not dominate.
# Usage: benches/poses_ab.sh N BIN [BIN ...]   (e.g. 7 /path/to/before/cdpr target/release/cdpr)
set -euo pipefail
BENCH=${CDPR_BENCH_SPECS:-$(cd "$(dirname "$0")/.." && pwd)/../shared/bench}
n=$1
shift
W=$(mktemp -d)
OUT=$(mktemp -d -p /dev/shm)
trap 'rm -rf "$W" "$OUT"' EXIT
sed 's/^name = "w1"/name = "w1p"/' "$BENCH/w1.toml" > "$W/w1p.toml"
printf '[output]\nposes = true\n' >> "$W/w1p.toml"
uptime
for _ in $(seq "$n"); do
  for k in $(seq $#); do
    bin=${!k}
    /usr/bin/time -o "$W/t" -f "%e %U %S %M" "$bin" sweep "$W/w1p.toml" --out "$OUT/$k" \
      --overwrite --quiet
    read -r w u s m < "$W/t"
    echo "$w $(awk -v u="$u" -v s="$s" 'BEGIN { print u + s }') $m" >> "$W/runs.$k"
  done
done
stat() { # column of runs.$k: min and median
  sort -n -k1,1 <(cut -d' ' -f"$2" "$W/runs.$1") | awk '{ v[NR] = $1 } END { printf "min %.2f med %.2f", v[1], v[int((NR + 1) / 2)] }'
}
for k in $(seq $#); do
  rss=$(cut -d' ' -f3 "$W/runs.$k" | sort -n | tail -1)
  bytes=$(du -sb "$OUT/$k/w1p/poses" | cut -f1)
  echo "${!k}: wall $(stat "$k" 1) s | cpu $(stat "$k" 2) s | max rss ${rss} KB | poses ${bytes} B"
done
