#!/bin/bash
# `dexsynth refine` and `dexsynth dro matrix` on bad input: exit status 2 for a bad command line, 1 for a
# bad file (docs/RELIABILITY.md), a message naming the input and the field, and no output file. Usage: cli_bad_input.sh DEXSYNTH_BINARY (DEXSYNTH_ASSETS set).
set -u
BIN=$1
ASSETS=${DEXSYNTH_ASSETS:?set DEXSYNTH_ASSETS}
ALLEGRO=$ASSETS/hands/allegro_hand/allegro_hand_right.urdf
BARRETT=$ASSETS/hands/barrett_hand/bhand_model.urdf
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
failures=0

"$BIN" generate --hand "$ALLEGRO" --object sphere:0.04 -n 2 --seed 1 --explore-steps 20 --quiet --out "$WORK/g.h5" > /dev/null
"$BIN" dro matrix --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/g.h5" --out "$WORK/m.h5" > /dev/null
"$BIN" dro matrix --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/g.h5" --out "$WORK/m.npy" > /dev/null
[[ -f $WORK/m.h5 && -f $WORK/m.npy && -f $WORK/m.object_points.npy ]] || { echo "setup failed"; exit 1; }

# expect_error STATUS OUT WORD... -- COMMAND...: exit status STATUS, every WORD in stderr, OUT not created.
expect_error() {
  local expected=$1 out=$2
  shift 2
  local words=()
  while [[ $1 != -- ]]; do words+=("$1"); shift; done
  shift
  "$@" > /dev/null 2> "$WORK/stderr"
  local status=$?
  if [[ $status != "$expected" ]]; then echo "FAIL (status $status, expected $expected): $*"; cat "$WORK/stderr"; failures=$((failures + 1)); fi
  for word in "${words[@]}"; do
    grep -qF -- "$word" "$WORK/stderr" || { echo "FAIL: '$word' not in: $(cat "$WORK/stderr")"; failures=$((failures + 1)); }
  done
  [[ -e $out ]] && { echo "FAIL: $out was written"; failures=$((failures + 1)); }
  rm -f "$out"
}

OUT=$WORK/out.h5
expect_error 1 "$OUT" "m.h5" "hand" "allegro_right" -- \
  "$BIN" refine --hand "$BARRETT" --object sphere:0.04 --in "$WORK/m.h5" --out "$OUT"
expect_error 1 "$OUT" "object_points" "do not match" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.08 --in "$WORK/m.h5" --out "$OUT"
expect_error 2 "$OUT" "--in" "no such file" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/missing.h5" --out "$OUT"
expect_error 2 "$OUT" "--multilateration" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.h5" --multilateration fast --out "$OUT"
expect_error 2 "$OUT" "--target-weight" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.h5" --target-weight -1 --out "$OUT"
expect_error 2 "$OUT" "--nlopt-option" "max_iterations" "max_evaluations" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.h5" --nlopt-option max_iterations=5 --out "$OUT"
expect_error 2 "$OUT" "--nlopt-option relative_x_tolerance" "-1" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.h5" --nlopt-option relative_x_tolerance=-1 --out "$OUT"
expect_error 2 "$WORK/n.h5" "--noise" -- \
  "$BIN" dro matrix --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/g.h5" --noise -0.001 --out "$WORK/n.h5"
expect_error 1 "$WORK/n.h5" "joint" -- \
  "$BIN" dro matrix --hand "$BARRETT" --object sphere:0.04 --in "$WORK/g.h5" --out "$WORK/n.h5"
rm "$WORK/m.object_points.npy"
expect_error 1 "$OUT" "object cloud" "m.object_points.npy" -- \
  "$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.npy" --out "$OUT"
# And the good case writes a grasp file that validate reads.
"$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/m.h5" --quiet --out "$OUT" || failures=$((failures + 1))
"$BIN" validate --hand "$ALLEGRO" --object sphere:0.04 --in "$OUT" --protocol paper --out "$WORK/v.h5" > /dev/null \
  || { echo "FAIL: validate did not read the refined grasps"; failures=$((failures + 1)); }
# --nlopt-option reaches the solver: a budget of 5 evaluations ends every solve there.
"$BIN" refine --hand "$ALLEGRO" --object sphere:0.04 --in "$WORK/g.h5" --contact-passes 1 \
  --nlopt-option max_evaluations=5 --quiet --out "$WORK/budget.h5" || failures=$((failures + 1))
/usr/bin/python3 - "$WORK/budget.h5" <<'PY' || failures=$((failures + 1))
import sys, h5py
with h5py.File(sys.argv[1]) as f:
    statuses = [s.decode() for s in f["solver_status"][:]]
    iterations = list(f["solver_iterations"][:])
ok = all(s == "MAXEVAL_REACHED" for s in statuses) and all(i == 5 for i in iterations)
print("" if ok else f"FAIL: --nlopt-option max_evaluations=5 gave {statuses} {iterations}")
sys.exit(0 if ok else 1)
PY
echo "$failures failures"
[[ $failures == 0 ]]
