#!/usr/bin/env bash
# Crash consistency of `dexsynth dataset build` and `dataset filter` at scale: each is run once without
# interruption (the reference), then killed with SIGKILL at ROUNDS random moments (seeded) and resumed;
# after every kill each chunk or part file on disk must be a complete HDF5 file, and at the end the resumed
# output must hold every grasp exactly once (no grasp lost, none duplicated) and be byte-identical (cmp)
# to the reference. A finished run is checked and started again from scratch, so every round kills a run.
# Then a full disk: a build into a 256 KiB and a 512 KiB tmpfs (where `mount -t tmpfs` works, as root) must fail with
# status 1 and a message naming the file and the reason, leaving the chunks written before intact and no
# temporary file; given room again, the same command resumes to the bytes of an uninterrupted build.
# Usage: scripts/crash_consistency.sh [ROUNDS (20)] [SEED (1)]; DEXSYNTH (default build/apps/dexsynth),
# WORK (default a temporary folder, removed at the end unless KEEP=1).
set -euo pipefail
rounds=${1:-20} seed=${2:-1}
root=$(cd "$(dirname "$0")/.." && pwd)
dexsynth=${DEXSYNTH:-$root/build/apps/dexsynth}
hand=$root/assets/demo_hand/demo_hand.urdf
work=${WORK:-$(mktemp -d)}
mkdir -p "$work"
tmpfs=$work/full_disk
cleanup() {
  mountpoint -q "$tmpfs" 2> /dev/null && umount "$tmpfs"
  [[ ${KEEP:-0} == 1 ]] || rm -rf "$work"
}
trap cleanup EXIT
RANDOM=$seed  # every kill moment follows from the seed
fail() { echo "crash_consistency: FAIL: $*" >&2; exit 1; }
[[ -x $dexsynth ]] || fail "no program at $dexsynth (build it, or set DEXSYNTH)"

build=(dataset build --hand "$hand" --objects builtin:4 --objects cylinder:0.025,0.08 --grasps-per-object 12
       --chunk-size 2 --seed 7 --explore-steps 300 --threads 2 --quiet)
filter=(dataset filter --protocol paper --part-size 3 --threads 2 --quiet)
objects=5 per_object=12

# check_files FOLDER: every .h5 under FOLDER (chunks, parts; not the temporaries) opens and reads whole.
check_files() {
  /usr/bin/python3 - "$1" << 'PY'
import sys, pathlib, h5py
bad = []
count = 0
for path in sorted(pathlib.Path(sys.argv[1]).rglob("*.h5")):
    count += 1
    try:
        with h5py.File(path, "r") as f:
            f.visititems(lambda name, item: item[()] if isinstance(item, h5py.Dataset) else None)
            dict(f.attrs)
    except Exception as error:
        bad.append(f"{path}: {error}")
if bad:
    print("\n".join(bad)); sys.exit(1)
print(count)
PY
}

# check_grasps FILE REFERENCE build|filter: every (object_index, grasp_index) once (all of them for a
# build, the reference's for a filter) and the same q as the reference's.
check_grasps() {
  /usr/bin/python3 - "$1" "$2" "$objects" "$per_object" "$3" << 'PY'
import sys, h5py, numpy as np
path, reference, objects, per_object, mode = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5]
with h5py.File(path, "r") as f, h5py.File(reference, "r") as r:
    keys = list(zip(f["object_index"][:], f["grasp_index"][:]))
    unique = set(keys)
    # A build holds every (object, grasp); a filter what the reference filter kept.
    expected = {(o, g) for o in range(objects) for g in range(per_object)} if mode == "build" else \
               set(zip(r["object_index"][:], r["grasp_index"][:]))
    lost, duplicated, extra = len(expected - unique), len(keys) - len(unique), len(unique - expected)
    same_q = f["q"].shape == r["q"].shape and np.array_equal(f["q"][:], r["q"][:])
print(f"{len(keys)} grasps, {lost} lost, {duplicated} duplicated, {extra} unexpected, q {'equal' if same_q else 'DIFFERENT'}")
sys.exit(0 if lost == duplicated == extra == 0 and same_q else 1)
PY
}

# killed_rounds NAME OUT RESULT COMMAND...: runs of COMMAND (writing under OUT, ending with RESULT), each
# killed with SIGKILL at a random moment within the reference's duration (REF_MS), resumed by the next, until
# ROUNDS runs were killed while running; a run that finishes first is checked against the reference and
# started again from nothing. After every kill each file under OUT must read whole.
killed_rounds() {
  local name=$1 out=$2 result=$3
  shift 3
  local kills=0 finished=0 attempts=0
  while ((kills < rounds)); do
    attempts=$((attempts + 1))
    ((attempts <= 4 * rounds)) || fail "$name: only $kills of $attempts runs were still running when killed"
    local delay_ms=$((RANDOM % REF_MS + 50))
    mkdir -p "$(dirname "$result")"
    "$dexsynth" "$@" > /dev/null 2>> "$work/$name.stderr" &
    local pid=$!
    sleep "$(printf '%d.%03d' $((delay_ms / 1000)) $((delay_ms % 1000)))"
    if kill -9 "$pid" 2> /dev/null; then kills=$((kills + 1)); fi
    wait "$pid" 2> /dev/null || true
    check_files "$out" > "$work/check.txt" ||
      fail "$name run $attempts (killed at ${delay_ms} ms): a corrupt file: $(cat "$work/check.txt")"
    if [[ -f $result ]]; then
      finished=$((finished + 1))
      cmp "$result" "$REFERENCE" || fail "$name run $attempts: a finished run differs from the reference"
      rm -rf "$out" "$result" "$result.parts"
    fi
  done
  # Resume to the end.
  mkdir -p "$(dirname "$result")"
  "$dexsynth" "$@" > /dev/null 2>> "$work/$name.stderr" ||
    fail "$name: the final resume failed: $(tail -3 "$work/$name.stderr")"
  cmp "$result" "$REFERENCE" || fail "$name: the killed and resumed run differs from the reference"
  local left
  left=$(find "$(dirname "$result")" -name '*.tmp-*' | wc -l)
  [[ $left == 0 ]] || fail "$name: $left temporary files of killed processes left after the resume"
  echo "crash_consistency: $name: $kills runs killed with SIGKILL while running ($finished more finished before their kill and were checked and restarted); $(check_grasps "$result" "$REFERENCE" "$name"); final file identical to the reference (cmp)"
}

ms() { date +%s%3N; }

# --- dataset build ---
start=$(ms)
"$dexsynth" "${build[@]}" --out "$work/reference" > /dev/null
REF_MS=$(($(ms) - start))
REFERENCE=$work/reference/grasps.h5
check_grasps "$REFERENCE" "$REFERENCE" build > /dev/null || fail "the reference build is not complete"
echo "crash_consistency: reference build: $((objects * per_object)) grasps in $REF_MS ms"
killed_rounds build "$work/killed" "$work/killed/grasps.h5" "${build[@]}" --out "$work/killed"

# --- dataset filter ---
start=$(ms)
"$dexsynth" "${filter[@]}" --in "$work/reference/grasps.h5" --out "$work/reference/filtered.h5" > /dev/null
REF_MS=$(($(ms) - start))
REFERENCE=$work/reference/filtered.h5
echo "crash_consistency: reference filter: $REF_MS ms"
killed_rounds filter "$work/filter" "$work/filter/filtered.h5" "${filter[@]}" --in "$work/reference/grasps.h5" \
  --out "$work/filter/filtered.h5"

# --- a full disk: the build fails cleanly, the chunks before stay intact, and once there is room again
# the same command resumes to the same bytes as a build that never ran out of space ---
full=(dataset build --hand "$hand" --objects builtin:4 --grasps-per-object 100 --chunk-size 25 --seed 7
      --explore-steps 1 --threads 2 --quiet)
mkdir -p "$tmpfs"
if mount -t tmpfs -o size=64k tmpfs "$tmpfs" 2> /dev/null; then
  umount "$tmpfs"
  "$dexsynth" "${full[@]}" --out "$work/full_reference" > /dev/null
  # 256 KiB fills while the chunks are written, 512 KiB while they are merged into grasps.h5.
  for size in 256k 512k; do
    mount -t tmpfs -o size=$size tmpfs "$tmpfs"
    status=0
    "$dexsynth" "${full[@]}" --out "$tmpfs/ds" > /dev/null 2> "$work/full.stderr" || status=$?
    [[ $status == 1 ]] || fail "a build into a full $size disk exited $status (expected 1; above 128 is a crash)"
    grep -q "No space left on device" "$work/full.stderr" ||
      fail "full disk: the message does not say so: $(tail -c 400 "$work/full.stderr")"
    grep -q "internal error" "$work/full.stderr" && fail "full disk: reported as an internal error"
    chunks=$(check_files "$tmpfs/ds") || fail "full disk: a chunk written before the disk filled is corrupt: $chunks"
    left=$(find "$tmpfs" -name '*.tmp-*' | wc -l)
    [[ $left == 0 ]] || fail "full disk: $left temporary files left"
    echo "crash_consistency: full disk ($size): exit status $status, $chunks files intact, no temporaries left; message: $(grep -m1 "error" "$work/full.stderr" | sed "s|$tmpfs/||g" | head -c 400)"
    mount -o remount,size=64m "$tmpfs"
    "$dexsynth" "${full[@]}" --out "$tmpfs/ds" > /dev/null || fail "full disk: the resume with room again failed"
    cmp "$tmpfs/ds/grasps.h5" "$work/full_reference/grasps.h5" || fail "full disk: the resumed build differs"
    echo "crash_consistency: full disk ($size): resumed with room again, identical to an uninterrupted build (cmp)"
    umount "$tmpfs"
  done
else
  echo "crash_consistency: full disk not tested (mount -t tmpfs needs root)"
fi
echo "crash_consistency: all checks passed"
