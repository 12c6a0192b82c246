#!/usr/bin/env bash
# The main job on the built-in demo hand and object: installs what is missing, builds, generates grasps,
# tests them in simulation (the paper's protocol) and writes the dataset to out/demo/.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
dexsynth="$root/build/apps/dexsynth"
hand="$root/assets/demo_hand/demo_hand.urdf"
object="cylinder:0.025,0.08"  # procedural: generated in code, radius 2.5 cm, length 8 cm
out="$root/out/demo"
mkdir -p "$out"
"$dexsynth" hand info "$hand"
"$dexsynth" generate --hand "$hand" --object "$object" -n 32 --seed 0 --out "$out/grasps.h5"
"$dexsynth" validate --hand "$hand" --object "$object" --protocol paper --in "$out/grasps.h5" \
  --out "$out/dataset.h5"
echo "demo: grasps in $out/grasps.h5, simulated and filtered dataset in $out/dataset.h5"
