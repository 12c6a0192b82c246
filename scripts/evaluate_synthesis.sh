#!/usr/bin/env bash
# Synthesis quality on real hands and objects: N grasps per (hand, object) with `dexsynth generate`, then
# a summary (docs/SYNTHESIS.md records a run). Usage: [HANDS="..."] scripts/evaluate_synthesis.sh OUT_DIR [N] [OBJECTS...]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
dexsynth="${DEXSYNTH:-$root/build/apps/dexsynth}"  # DEXSYNTH=PATH runs another build
out="${1:?usage: evaluate_synthesis.sh OUT_DIR [N] [OBJECTS...]}"
n="${2:-100}"
shift $(( $# >= 2 ? 2 : 1 ))
objects=("$@")
if [[ ${#objects[@]} -eq 0 ]]; then
  objects=(contactdb/apple contactdb/banana contactdb/bowl contactdb/camera contactdb/coffeemug contactdb/cubemedium
           contactdb/cylindermedium contactdb/duck contactdb/elephant contactdb/flashlight contactdb/hammer
           contactdb/lightbulb contactdb/mouse contactdb/mug contactdb/spheremedium contactdb/teapot
           contactdb/toothpaste contactdb/torusmedium contactdb/waterbottle contactdb/alarmclock)
fi
# HANDS="barrett_hand/bhand_model.urdf ..." evaluates only those (paths under hands/); GENERATE_ARGS="..."
# adds flags to every `dexsynth generate` (e.g. --link-penetration).
read -r -a hands <<< "${HANDS:-allegro_hand/allegro_hand_left.urdf barrett_hand/bhand_model.urdf \
shadow_hand/shadow_hand_right.urdf leap_hand/leap_hand_right.urdf}"
mkdir -p "$out"
for hand in "${hands[@]}"; do
  for object in "${objects[@]}"; do
    name=$(basename "$object")
    file="$out/$(basename "$hand" .urdf)__$name.h5"
    [[ -f "$file" ]] && continue
    "$dexsynth" generate --hand "$assets/hands/$hand" --object "$assets/objects/$object/$name.stl" \
      -n "$n" --seed 0 --out "$file.tmp" --quiet ${GENERATE_ARGS:-} && mv "$file.tmp" "$file"
  done
done
/usr/bin/python3 "$root/scripts/summarize_grasps.py" "$out"/*.h5
