#!/usr/bin/env bash
# Success rates of generated grasps under both protocols: runs `dexsynth validate` on every grasp file
# of a directory made by evaluate_synthesis.sh and prints a table per hand.
# Usage: scripts/evaluate_validation.sh GRASP_DIR [PROTOCOLS...]   (default: paper strict)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
dexsynth="${DEXSYNTH:-$root/build/apps/dexsynth}"  # DEXSYNTH=PATH runs another build
dir="${1:?usage: evaluate_validation.sh GRASP_DIR [PROTOCOLS...]}"
shift
protocols=("$@")
[[ ${#protocols[@]} -eq 0 ]] && protocols=(paper strict)
declare -A hand_files=([allegro_hand_left]=allegro_hand/allegro_hand_left.urdf [bhand_model]=barrett_hand/bhand_model.urdf
                       [shadow_hand_right]=shadow_hand/shadow_hand_right.urdf [leap_hand_right]=leap_hand/leap_hand_right.urdf)
for protocol in "${protocols[@]}"; do
  for file in "$dir"/*__*.h5; do
    [[ "$file" == *.valid.* ]] && continue
    base=$(basename "$file" .h5)
    hand=${base%%__*}
    object=${base##*__}
    result="$dir/$base.valid.$protocol.h5"
    [[ -f "$result" ]] && continue
    "$dexsynth" validate --hand "$assets/hands/${hand_files[$hand]}" \
      --object "$assets/objects/contactdb/$object/$object.stl" --protocol "$protocol" --in "$file" --out "$result.tmp" \
      && mv "$result.tmp" "$result"
  done
done
/usr/bin/python3 - "$dir" "${protocols[@]}" <<'PY'
import collections, glob, sys
import h5py, numpy as np
directory, protocols = sys.argv[1], sys.argv[2:]
print("| hand | protocol | objects | grasps | success | filtered (paper: also within 5 cm) |")
print("|---|---|---|---|---|---|")
for protocol in protocols:
    per_hand = collections.defaultdict(lambda: [0, 0, 0, 0])
    for path in sorted(glob.glob(f"{directory}/*.valid.{protocol}.h5")):
        hand = path.split("/")[-1].split("__")[0]
        with h5py.File(path, "r") as f:
            success = f["success"][:].astype(bool)
            keep = f["filter_success"][:].astype(bool) if "filter_success" in f else success
        stats = per_hand[hand]
        stats[0] += 1; stats[1] += len(success); stats[2] += success.sum(); stats[3] += keep.sum()
    for hand, (objects, grasps, ok, kept) in sorted(per_hand.items()):
        print(f"| {hand} | {protocol} | {objects} | {grasps} | {100 * ok / grasps:.1f} % | {100 * kept / grasps:.1f} % |")
PY
