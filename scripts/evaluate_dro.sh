#!/bin/bash
# The D(R,O) initialiser under noise and from rough starts (docs/DRO.md):
#   noise: grasps from `generate`, their exact matrices with Gaussian noise of 1, 2, 5, 10 mm on every entry
#          and with 30 % of rows corrupted (the row of its point moved 3 cm in a random direction); each
#          recovered with the seed's closed-form multilateration and the robust variant, refined, validated
#          under paper and strict: point error, link pose error, success.
#   rough: the grasps that hold under paper, base moved 2 cm and turned 15 degrees about the palm, joints
#          moved by 10 % of their range; validated as they are and after refinement.
# Usage: scripts/evaluate_dro.sh OUT [noise|rough|all] [BUILD_DIR]
#   env: HANDS="allegro_right leap_right", OBJECTS="apple cylindermedium mug", N=10, DEXSYNTH_ASSETS.
# Resumes: a file that exists is not made again. Summary tables: OUT/noise.md, OUT/rough.md.
set -euo pipefail
OUT=${1:?usage: evaluate_dro.sh OUT [noise|rough|all] [BUILD_DIR]}
STAGE=${2:-all}
BUILD=${3:-build}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN=$(cd "$BUILD" && pwd)/apps/dexsynth
ASSETS=${DEXSYNTH_ASSETS:-$ROOT/../shared/assets}
HANDS=${HANDS:-allegro_right leap_right}
OBJECTS=${OBJECTS:-apple cylindermedium mug}
N=${N:-10}
THREADS=${THREADS:-2}
mkdir -p "$OUT"

urdf() {
  case $1 in
    allegro_right) echo "$ASSETS/hands/allegro_hand/allegro_hand_right.urdf" ;;
    leap_right) echo "$ASSETS/hands/leap_hand/leap_hand_right.urdf" ;;
    shadow_right) echo "$ASSETS/hands/shadow_hand/shadow_hand_right.urdf" ;;
    barrett) echo "$ASSETS/hands/barrett_hand/bhand_model.urdf" ;;
    inspire_right) echo "$ASSETS/hands/inspire_hand/inspire_hand_right.urdf" ;;
    *) echo "unknown hand $1" >&2; exit 2 ;;
  esac
}

# make FILE COMMAND...: runs COMMAND unless FILE exists.
make() {
  local file=$1
  shift
  [[ -f $file ]] && return 0
  "$@" >> "$OUT/log.txt" 2>&1 || { echo "failed: $*" >&2; tail -5 "$OUT/log.txt" >&2; exit 1; }
}

validate_both() {  # HAND OBJECT IN
  for protocol in paper strict; do
    make "${3%.h5}.$protocol.h5" "$BIN" validate --hand "$1" --object "$2" --in "$3" --protocol $protocol \
      --threads "$THREADS" --out "${3%.h5}.$protocol.h5"
  done
}

for hand in $HANDS; do
  for object in $OBJECTS; do
    H=$(urdf "$hand")
    O="$ASSETS/objects/contactdb/$object/$object.stl"
    D="$OUT/$hand/$object"
    mkdir -p "$D"
    make "$D/grasps.h5" "$BIN" generate --hand "$H" --object "$O" -n "$N" --seed 1 --threads "$THREADS" --quiet \
      --out "$D/grasps.h5"
    validate_both "$H" "$O" "$D/grasps.h5"
    if [[ $STAGE == noise || $STAGE == all ]]; then
      for condition in exact:0:0 n1:0.001:0 n2:0.002:0 n5:0.005:0 n10:0.01:0 c30:0:0.3; do
        IFS=: read -r name noise corrupt <<< "$condition"
        make "$D/m_$name.h5" "$BIN" dro matrix --hand "$H" --object "$O" --in "$D/grasps.h5" --seed 2 \
          --noise "$noise" --corrupt "$corrupt" --out "$D/m_$name.h5"
        for method in closed-form robust; do
          # The seed's pipeline (closed form, plain Kabsch) against the robust one (IRLS both).
          fit=$([[ $method == closed-form ]] && echo --plain-fit || true)
          make "$D/r_${name}_$method.h5" "$BIN" refine --hand "$H" --object "$O" --in "$D/m_$name.h5" \
            --multilateration $method $fit --threads "$THREADS" --quiet --out "$D/r_${name}_$method.h5"
          validate_both "$H" "$O" "$D/r_${name}_$method.h5"
        done
      done
    fi
    if [[ $STAGE == rough || $STAGE == all ]]; then
      make "$D/rough.h5" "$BIN" dro perturb --hand "$H" --in "$D/grasps.h5" --seed 3 --translation 0.02 \
        --rotation 15 --joints 0.1 --out "$D/rough.h5"
      validate_both "$H" "$O" "$D/rough.h5"
      make "$D/rough_refined.h5" "$BIN" refine --hand "$H" --object "$O" --in "$D/rough.h5" --threads "$THREADS" \
        --quiet --out "$D/rough_refined.h5"
      validate_both "$H" "$O" "$D/rough_refined.h5"
    fi
  done
done

/usr/bin/python3 - "$OUT" "$STAGE" $HANDS -- $OBJECTS <<'PYTHON'
import os, sys
import h5py
import numpy as np

out, stage = sys.argv[1], sys.argv[2]
rest = sys.argv[3:]
split = rest.index("--")
hands, objects = rest[:split], rest[split + 1:]

def success(path):
    with h5py.File(path, "r") as f:
        return f["success"][:].astype(bool)

def column(path, name):
    with h5py.File(path, "r") as f:
        return f[name][:]

if stage in ("noise", "all"):
    rows = []
    for name, label in [("exact", "exact"), ("n1", "1 mm"), ("n2", "2 mm"), ("n5", "5 mm"), ("n10", "10 mm"),
                        ("c30", "30 % rows")]:
        for method in ("closed-form", "robust"):
            point, position, angle, cloud, paper, strict, n = [], [], [], [], [], [], 0
            for hand in hands:
                for obj in objects:
                    d = os.path.join(out, hand, obj)
                    r = os.path.join(d, f"r_{name}_{method}.h5")
                    if not os.path.exists(r.replace(".h5", ".strict.h5")):
                        continue
                    point += list(column(r, "dro_point_error"))
                    position += list(column(r, "dro_link_position_error"))
                    angle += list(column(r, "dro_link_angle_error"))
                    cloud += list(column(r, "dro_recovered_cloud_error"))
                    paper += list(success(r.replace(".h5", ".paper.h5")))
                    strict += list(success(r.replace(".h5", ".strict.h5")))
            if not paper:
                continue
            rows.append(f"| {label} | {method} | {1000 * np.median(point):.2f} | {1000 * np.median(position):.2f} | "
                        f"{np.median(angle):.2f} | {1000 * np.median(cloud):.2f} | "
                        f"{np.mean(paper) * 100:.0f} % ({sum(paper)}/{len(paper)}) | "
                        f"{np.mean(strict) * 100:.0f} % ({sum(strict)}/{len(strict)}) |")
    base_paper, base_strict = [], []
    for hand in hands:
        for obj in objects:
            g = os.path.join(out, hand, obj, "grasps.h5")
            if os.path.exists(g.replace(".h5", ".strict.h5")):
                base_paper += list(success(g.replace(".h5", ".paper.h5")))
                base_strict += list(success(g.replace(".h5", ".strict.h5")))
    text = ["| matrix | multilateration | point error (mm, median) | link position error (mm) | link angle (deg) | "
            "recovered cloud max error (mm) | refined: paper | refined: strict |",
            "|---|---|---|---|---|---|---|---|"] + rows
    text.append(f"\nThe source grasps themselves: paper {np.mean(base_paper) * 100:.0f} % "
                f"({sum(base_paper)}/{len(base_paper)}), strict {np.mean(base_strict) * 100:.0f} % "
                f"({sum(base_strict)}/{len(base_strict)}).")
    open(os.path.join(out, "noise.md"), "w").write("\n".join(text) + "\n")
    print("\n".join(text))

if stage in ("rough", "all"):
    lines = ["| hand | object | source grasps held: paper / strict | perturbed, held again: paper / strict | "
             "perturbed and refined, held again: paper / strict |", "|---|---|---|---|---|"]
    total = np.zeros(7, int)
    for hand in hands:
        for obj in objects:
            d = os.path.join(out, hand, obj)
            if not os.path.exists(os.path.join(d, "rough_refined.strict.h5")):
                continue
            held_p, held_s = success(os.path.join(d, "grasps.paper.h5")), success(os.path.join(d, "grasps.strict.h5"))
            rough_p, rough_s = success(os.path.join(d, "rough.paper.h5")), success(os.path.join(d, "rough.strict.h5"))
            ref_p = success(os.path.join(d, "rough_refined.paper.h5"))
            ref_s = success(os.path.join(d, "rough_refined.strict.h5"))
            counts = np.array([len(held_p), held_p.sum(), held_s.sum(), (rough_p & held_p).sum(),
                               (rough_s & held_s).sum(), (ref_p & held_p).sum(), (ref_s & held_s).sum()])
            total += counts
            lines.append(f"| {hand} | {obj} | {counts[1]} / {counts[2]} of {counts[0]} | {counts[3]} / {counts[4]} | "
                         f"{counts[5]} / {counts[6]} |")
    lines.append(f"| all | | {total[1]} / {total[2]} of {total[0]} | {total[3]} / {total[4]} | {total[5]} / {total[6]} |")
    open(os.path.join(out, "rough.md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
PYTHON
