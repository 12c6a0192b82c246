#!/usr/bin/env bash
# The main job on the built-in demo hand: installs what is missing, builds, then runs dexsynth on it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
dexsynth="$root/build/apps/dexsynth"
hand="$root/assets/demo_hand/demo_hand.urdf"
"$dexsynth" hand info "$hand"
"$dexsynth" hand fk "$hand" --canonical
