#!/usr/bin/env bash
# Grasp firmness on the four seed hands x every shared object (docs/SYNTHESIS.md, "Firmness on all 54
# objects"): N grasps per hand and object with `dexsynth generate` (one thread per process, two processes
# at a time, CPU seconds of each recorded), each file validated under `paper` and `strict`, then one table
# per hand. Resumable: finished files are kept and skipped. OBJECTS="..." replaces the shared objects by
# meshes or procedural specs (e.g. "box:0.2,0.03,0.01 cylinder:0.01,0.3").
# Usage: [HANDS="..."] [OBJECTS="..."] [JOBS=2] [GENERATE_ARGS="..."] scripts/evaluate_firmness.sh OUT_DIR [N] [SEED]
set -euo pipefail
if [[ "${1:-}" == "-h" || "${1:-}" == "--help" || $# -lt 1 ]]; then
  sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'
  exit $(( $# < 1 ? 2 : 0 ))
fi
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
dexsynth="${DEXSYNTH:-$root/build/apps/dexsynth}"  # DEXSYNTH=PATH runs another build
out="$1"
n="${2:-40}"
seed="${3:-0}"
read -r -a hands <<< "${HANDS:-allegro_hand/allegro_hand_right.urdf barrett_hand/bhand_model.urdf \
leap_hand/leap_hand_right.urdf shadow_hand/shadow_hand_right.urdf}"
mkdir -p "$out"
jobs_file="$out/jobs.txt"
: > "$jobs_file"
for hand in "${hands[@]}"; do
  if [[ -n "${OBJECTS:-}" ]]; then read -r -a objects <<< "$OBJECTS"
  else objects=("$assets"/objects/contactdb/*/*.stl "$assets"/objects/ycb/*/*.obj); fi
  for mesh in "${objects[@]}"; do
    echo "$hand $mesh" >> "$jobs_file"
  done
done

one() {  # HAND MESH: generate, then validate under both protocols, each step skipped when done
  local hand=$1 mesh=$2
  local object file
  if [[ -f "$mesh" ]]; then  # collection_name, as <collection>/<name>/<name>.stl
    object="$(basename "$(dirname "$(dirname "$mesh")")")_$(basename "$(dirname "$mesh")")"
  else  # a procedural spec
    object=$(echo "$mesh" | tr ':,' '_-')
  fi
  file="$out/$(basename "$hand" .urdf)__$object"
  if [[ ! -f "$file.h5" ]]; then
    /usr/bin/time -f "%U %S" -o "$file.cpu.tmp" "$dexsynth" generate --hand "$assets/hands/$hand" \
      --object "$mesh" -n "$n" --seed "$seed" --threads 1 --quiet ${GENERATE_ARGS:-} --out "$file.h5.tmp" \
      > /dev/null
    mv "$file.cpu.tmp" "$file.cpu" && mv "$file.h5.tmp" "$file.h5"
  fi
  for protocol in paper strict; do
    [[ -f "$file.$protocol.h5" ]] && continue
    "$dexsynth" validate --hand "$assets/hands/$hand" --object "$mesh" --protocol "$protocol" --threads 1 \
      --in "$file.h5" --out "$file.$protocol.h5.tmp" > /dev/null
    mv "$file.$protocol.h5.tmp" "$file.$protocol.h5"
  done
  echo "$(basename "$file")"
}
export -f one
export out n seed assets dexsynth GENERATE_ARGS
total=$(wc -l < "$jobs_file")
# shellcheck disable=SC2016
xargs -P "${JOBS:-2}" -L 1 bash -c 'one "$0" "$1"' < "$jobs_file" | awk -v total="$total" '{ printf "%d/%d %s\n", NR, total, $0 }'

/usr/bin/python3 - "$out" <<'PY'
import collections, glob, sys
import h5py, numpy as np
out = sys.argv[1]
hands = collections.defaultdict(lambda: collections.defaultdict(list))
for path in sorted(glob.glob(f"{out}/*__*.h5")):
    if path.endswith((".paper.h5", ".strict.h5")):
        continue
    stem = path[:-3]
    hand = stem.split("/")[-1].split("__")[0]
    h = hands[hand]
    with h5py.File(path, "r") as g, h5py.File(stem + ".paper.h5", "r") as p, h5py.File(stem + ".strict.h5", "r") as s:
        h["paper"] += list(p["filter_success"][:].astype(bool))
        h["strict"] += list(s["success"][:].astype(bool))
        h["failure"] += [x.decode() if isinstance(x, bytes) else str(x) for x in s["failure"][:]]
        h["gap_mm"] += list(1000 * g["max_contact_distance"][:])
        h["penetration_mm"] += list(1000 * g["max_penetration"][:])
        h["attempts"] += list(g["synthesis_attempts"][:]) if "synthesis_attempts" in g else [1] * len(g["q"])
        h["diversity"].append(float(np.mean(np.std(g["q"][:], axis=0))))
        h["grasps"].append(len(g["q"]))
    user, system = map(float, open(stem + ".cpu").read().split()[:2])
    h["cpu"].append(user + system)
print("| hand | objects | grasps | paper | strict | strict failures: penetration / self / moved / rotated | "
      "median gap (mm) | median penetration (mm) | diversity | attempts per grasp | grasps per CPU-s | strict holds per CPU-s |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for hand, h in sorted(hands.items()):
    n = len(h["strict"])
    c = collections.Counter(h["failure"])
    cpu = sum(h["cpu"])
    print(f"| {hand} | {len(h['grasps'])} | {n} | {100 * np.mean(h['paper']):.1f} % | {100 * np.mean(h['strict']):.1f} % | "
          f"{c['penetration']} / {c['self_penetration']} / {c['moved']} / {c['rotated']} | "
          f"{np.median(h['gap_mm']):.2f} | {np.median(h['penetration_mm']):.2f} | {np.mean(h['diversity']):.3f} | "
          f"{np.mean(h['attempts']):.2f} | {n / cpu:.1f} | {np.sum(h['strict']) / cpu:.2f} |")
PY
