#!/usr/bin/env bash
# The main job on the built-in demo hand and objects: installs what is missing, builds, generates grasps
# (dataset build), tests them in simulation under the paper's protocol and keeps those that hold
# (dataset filter), and prints the statistics. Writes out/demo/; running it again resumes (or reuses) it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
dexsynth="$root/build/apps/dexsynth"
hand="$root/assets/demo_hand/demo_hand.urdf"
out="$root/out/demo"
"$dexsynth" hand info "$hand"
# Procedural objects, generated in code: a cylinder (radius 2.5 cm, length 8 cm) and two built-in spheres.
build() {
  "$dexsynth" dataset build --hand "$hand" --objects cylinder:0.025,0.08 --objects builtin:2 \
    --grasps-per-object 32 --seed 0 --out "$out" 2> >(tee "$root/out/demo-build.err" >&2)
}
mkdir -p "$root/out"
# A demo folder from a version with other defaults cannot be resumed (the build refuses, naming the
# setting): it is moved aside and the demo starts afresh, so that the command stays true after an update.
if ! build; then
  grep -q "holds a dataset build with other settings" "$root/out/demo-build.err" || exit 1
  echo "demo: $out was built with other settings (an earlier version?); moved to $out.previous, starting afresh" >&2
  rm -rf "$out.previous"
  mv "$out" "$out.previous"
  build
fi
rm -f "$root/out/demo-build.err"
"$dexsynth" dataset filter --in "$out/grasps.h5" --protocol paper --out "$out/dataset.h5"
"$dexsynth" dataset stats "$out/dataset.h5"
echo "demo: grasps in $out/grasps.h5, simulated and filtered dataset in $out/dataset.h5 (docs/FORMAT.md)"
