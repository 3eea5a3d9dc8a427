#!/usr/bin/env bash
# Runs the spatial studies: sweeps every sweeps/spatial/*.toml and draws its [[plots]] into
# <out>/<name>/plots/*.png, and runs `cdpr optimize` on every study with an [optimize]
# table (<out>/<name>/optimize/{history.parquet,best.toml}).
#
#   sweeps/spatial/run_all.sh                 # as the files give them, into ./lake (release build)
#   sweeps/spatial/run_all.sh --coarsen 2     # 2x coarser grids (8x fewer poses): a quick look
#   sweeps/spatial/run_all.sh --out /data/lake --overwrite
#   CDPR=target/release/cdpr sweeps/spatial/run_all.sh   # use an existing binary
#
# A rerun resumes (finished sweeps are skipped); --overwrite recomputes everything.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="lake"
coarsen=1
extra=()
opt_extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --coarsen) coarsen="$2"; shift 2 ;;
    --overwrite) extra+=(--overwrite); shift ;;
    --threads) extra+=(--threads "$2"); opt_extra+=(--threads "$2"); shift 2 ;;
    -h|--help) sed -n '2,11p' "$0"; exit 0 ;;
    *) echo "run_all.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
if [ -n "${CDPR:-}" ]; then
  cdpr=("$CDPR")
else
  cargo build --release --quiet --manifest-path "$here/../../Cargo.toml"
  cdpr=(cargo run --release --quiet --manifest-path "$here/../../Cargo.toml" --)
fi
n=0
for spec in "$here"/*.toml; do
  n=$((n + 1))
  echo "== $(basename "$spec")" >&2
  "${cdpr[@]}" sweep "$spec" --out "$out" --coarsen "$coarsen" --quiet "${extra[@]}"
  if grep -q '^\[optimize\]' "$spec"; then
    echo "== optimize $(basename "$spec")" >&2
    "${cdpr[@]}" optimize "$spec" --out "$out" --coarsen "$coarsen" --quiet "${opt_extra[@]}"
  fi
done
figs=$(find "$out" -path '*/plots/*.png' | sort)
echo "ran $n studies; $(echo "$figs" | grep -c . ) figures:" >&2
echo "$figs"
