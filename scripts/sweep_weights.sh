#!/usr/bin/env bash
# Energy-weight sweep against measured success: for each configuration (a name and `dexsynth generate`
# flags), N grasps per object, validated under `paper` and `strict`; prints success, contact gap and
# penetration per configuration. Results are kept in OUT_DIR, so an interrupted sweep resumes.
# Usage: [DEXSYNTH=bin] [HAND=hands/...urdf] [N=40] [OBJECTS="apple mug ..."] \
#        scripts/sweep_weights.sh OUT_DIR NAME="FLAGS" [NAME="FLAGS" ...]
# Example: scripts/sweep_weights.sh /tmp/sweep fc1="" fc10="--weight force_closure=10"
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
dexsynth="${DEXSYNTH:-$root/build/apps/dexsynth}"
hand="$assets/${HAND:-hands/allegro_hand/allegro_hand_left.urdf}"
n="${N:-40}"
read -r -a objects <<< "${OBJECTS:-apple mug cubemedium cylindermedium duck}"
out="${1:?usage: sweep_weights.sh OUT_DIR NAME=\"FLAGS\" ...}"
shift
[[ $# -gt 0 ]] || { echo "sweep_weights.sh: give at least one NAME=\"FLAGS\" configuration" >&2; exit 2; }
mkdir -p "$out"
names=()
for config in "$@"; do
  name=${config%%=*} flags=${config#*=}
  [[ "$name" =~ ^[A-Za-z0-9_.-]+$ ]] || { echo "sweep_weights.sh: bad configuration name '$name'" >&2; exit 2; }
  names+=("$name")
  for object in "${objects[@]}"; do
    file="$out/${name}__$object.h5"
    if [[ ! -f "$file" ]]; then
      # shellcheck disable=SC2086  # the flags are meant to split into words
      "$dexsynth" generate --hand "$hand" --object "$assets/objects/contactdb/$object/$object.stl" \
        -n "$n" --seed 0 --out "$file.tmp" --quiet $flags > /dev/null
      mv "$file.tmp" "$file"
    fi
    for protocol in paper strict; do
      result="$file.$protocol.h5"
      [[ -f "$result" ]] && continue
      "$dexsynth" validate --hand "$hand" --object "$assets/objects/contactdb/$object" --in "$file" \
        --out "$result.tmp" --protocol "$protocol" > /dev/null
      mv "$result.tmp" "$result"
    done
  done
  echo "sweep_weights: $name done" >&2
done
/usr/bin/python3 - "$out" "${names[@]}" <<'PY'
import glob, sys
import h5py, numpy as np
out, names = sys.argv[1], sys.argv[2:]
print("| configuration | paper success | strict success | median gap, kept half (mm) | median penetration, kept half (mm) |")
print("|---|---|---|---|---|")
for name in names:
    rates, gaps, depths = {}, [], []
    for protocol in ("paper", "strict"):
        success = [h5py.File(f)["success"][:] for f in sorted(glob.glob(f"{out}/{name}__*.h5.{protocol}.h5"))]
        rates[protocol] = 100.0 * np.concatenate(success).mean()
    for f in sorted(glob.glob(f"{out}/{name}__*.h5")):
        if f.count(".h5") > 1:  # a validation result
            continue
        grasps = h5py.File(f)
        kept = np.argsort(grasps["energy"][:])[: len(grasps["energy"]) // 2]  # the ranking's lower half
        gaps += list(grasps["max_contact_distance"][:][kept])
        depths += list(grasps["max_penetration"][:][kept])
    print(f"| {name} | {rates['paper']:.1f} % | {rates['strict']:.1f} % | {1000 * np.median(gaps):.2f} |"
          f" {1000 * np.median(depths):.2f} |")
PY
