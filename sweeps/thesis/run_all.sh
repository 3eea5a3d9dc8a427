#!/usr/bin/env bash
# Reproduces the thesis: sweeps every chapter 4-5 map study in sweeps/thesis/*.toml and
# draws its [[plots]] into <out>/<name>/plots/*.png, runs the layout optimisations of
# sweeps/thesis/optimize/ (<out>/<name>/optimize/{history.parquet,best.toml}) and the
# chapter 6 trajectories of sweeps/thesis/trajectory/ (<out>/<name>/plots/*.png).
#
#   sweeps/thesis/run_all.sh                 # full resolution, into ./lake (release build)
#   sweeps/thesis/run_all.sh --coarsen 4     # 4x coarser grids: a quick look
#   sweeps/thesis/run_all.sh --out /data/lake --overwrite
#   sweeps/thesis/run_all.sh --maps-only     # only the chapter 4-5 maps
#   CDPR=target/release/cdpr sweeps/thesis/run_all.sh   # use an existing binary
#
# A rerun resumes (finished sweeps are skipped); --overwrite recomputes everything.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
out="lake"
coarsen=1
maps_only=0
extra=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --coarsen) coarsen="$2"; shift 2 ;;
    --overwrite) extra+=(--overwrite); shift ;;
    --maps-only) maps_only=1; shift ;;
    --threads) extra+=(--threads "$2"); shift 2 ;;
    -h|--help) sed -n '2,15p' "$0"; exit 0 ;;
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
done
if [ "$maps_only" = 0 ]; then
  for spec in "$here"/optimize/*.toml; do
    n=$((n + 1))
    echo "== optimize/$(basename "$spec")" >&2
    "${cdpr[@]}" optimize "$spec" --out "$out" --coarsen "$coarsen" --quiet
  done
  for spec in "$here"/trajectory/*.toml; do
    n=$((n + 1))
    echo "== trajectory/$(basename "$spec")" >&2
    "${cdpr[@]}" trajectory "$spec" --out "$out" --quiet
  done
fi
figs=$(find "$out" -path '*/plots/*.png' | sort)
echo "ran $n studies; $(echo "$figs" | grep -c . ) figures:" >&2
echo "$figs"
