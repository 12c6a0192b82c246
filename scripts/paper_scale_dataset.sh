#!/usr/bin/env bash
# The paper-scale dataset (docs/DATASET.md): the 54 shared objects and the 24 built-in ones, 1000 grasps
# each, for one hand; built, filtered under `paper`, and the kept grasps re-tested under `strict`; then the
# statistics and the D(R,O) export. Every stage resumes: after a stop, run the same command again.
# Usage: scripts/paper_scale_dataset.sh OUT_DIR [HAND_URDF] [GRASPS_PER_OBJECT]
# DEXSYNTH picks the program (default build/apps/dexsynth); stage wall times go to OUT_DIR/timing.txt.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
dexsynth="${DEXSYNTH:-$root/build/apps/dexsynth}"
out="${1:?usage: paper_scale_dataset.sh OUT_DIR [HAND_URDF] [GRASPS_PER_OBJECT]}"
hand="${2:-$assets/hands/allegro_hand/allegro_hand_left.urdf}"
n="${3:-1000}"
mkdir -p "$out"
stage() {
  local name=$1
  shift
  local start
  start=$(date +%s.%N)
  "$@"
  echo "$name $(echo "$(date +%s.%N) - $start" | bc) s on $(nproc) cores, $(date -u +%FT%TZ)" >> "$out/timing.txt"
}
stage build "$dexsynth" dataset build --hand "$hand" --objects "$assets/objects" --objects builtin:24 \
  --grasps-per-object "$n" --out "$out" --progress
stage filter-paper "$dexsynth" dataset filter --in "$out/grasps.h5" --protocol paper \
  --out "$out/filtered-paper.h5" --progress
stage retest-strict "$dexsynth" dataset filter --in "$out/filtered-paper.h5" --protocol strict --keep all \
  --out "$out/filtered-paper-strict.h5" --progress
"$dexsynth" dataset stats "$out/filtered-paper-strict.h5" --csv "$out/stats.csv" > "$out/stats.md"
# The kept grasps with their post-simulation q, in the D(R,O) Grasp code's data/ layout (written whole or
# not at all: a finished export is left alone when the script runs again).
[[ -d $out/dro ]] || "$dexsynth" dataset export --in "$out/filtered-paper.h5" --format dro --q q_final --out "$out/dro"
echo "paper_scale_dataset: $out/stats.md"
