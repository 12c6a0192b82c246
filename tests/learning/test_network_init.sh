#!/usr/bin/env bash
# --init dro:MODEL of `dexsynth generate` and `dexsynth dataset build` (apps/network_init.h): dexsynth hands
# the command to dexsynth-learn, the build gives the same bytes on 1 thread, 2 threads and 2 shards, its
# grasps start elsewhere than the random initialiser's, a run folder is not resumed with other starts, and
# bad values fail at once with the field named.
# Usage: test_network_init.sh DEXSYNTH HAND_URDF WORK_DIR
set -euo pipefail
dexsynth=$1 hand=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
fail() { echo "test_network_init: FAIL: $*" >&2; exit 1; }

# A model of a few steps: what it predicts does not matter here, only that it is one.
"$dexsynth" dataset build --hand "$hand" --objects builtin:8 --grasps-per-object 2 --chunk-size 2 --seed 1 \
  --explore-steps 20 --quiet --out "$work/data" > /dev/null
"$dexsynth" dro train --dataset "$work/data/grasps.h5" --hand "$hand" --out "$work/model" --steps 2 \
  --batch-size 2 --validation-grasps 2 --checkpoint-every 2 --threads 1 --quiet > /dev/null
model=$work/model/model.pt

common=(--hand "$hand" --objects builtin:2 --grasps-per-object 4 --chunk-size 2 --seed 3 --explore-steps 20
        --quiet --init "dro:$model")
"$dexsynth" dataset build "${common[@]}" --threads 1 --out "$work/t1" > /dev/null
"$dexsynth" dataset build "${common[@]}" --threads 2 --out "$work/t2" > /dev/null
cmp "$work/t1/grasps.h5" "$work/t2/grasps.h5" || fail "1 thread and 2 threads differ"
"$dexsynth" dataset build "${common[@]}" --threads 1 --shard 0/2 --out "$work/s" > /dev/null
"$dexsynth" dataset build "${common[@]}" --threads 1 --shard 1/2 --out "$work/s" > /dev/null
cmp "$work/t1/grasps.h5" "$work/s/grasps.h5" || fail "2 shards and 1 process differ"
grep -q '"init"' "$work/t1/run.json" || fail "run.json does not record the starts"

# The random initialiser's run differs, and the network's folder refuses it.
random=(--hand "$hand" --objects builtin:2 --grasps-per-object 4 --chunk-size 2 --seed 3 --explore-steps 20 --quiet)
"$dexsynth" dataset build "${random[@]}" --threads 1 --out "$work/random" > /dev/null
if cmp -s "$work/t1/grasps.h5" "$work/random/grasps.h5"; then fail "--init dro gave the random initialiser's bytes"; fi
if "$dexsynth" dataset build "${random[@]}" --out "$work/t1" > "$work/refused.txt" 2>&1; then
  fail "a network-started run folder was resumed with the random initialiser"
fi
grep -q "init" "$work/refused.txt" || fail "the refusal does not name init: $(cat "$work/refused.txt")"

# generate runs through dexsynth-learn and records its --init.
"$dexsynth" generate --hand "$hand" --object sphere:0.04 -n 2 --explore-steps 20 --init "dro:$model" \
  --out "$work/g.h5" > "$work/g.txt"
grep -q "in the network and its recovery" "$work/g.txt" || fail "generate --init dro: $(cat "$work/g.txt")"
/usr/bin/python3 -c 'import h5py, json, sys; sys.exit(json.loads(h5py.File(sys.argv[1])["/"].attrs["options"])["init"] != "dro:" + sys.argv[2])' \
  "$work/g.h5" "$model" || fail "the grasp file's options do not record --init"

# Bad values: a usage error (2) naming --init, or a data error (1) naming the file.
expect() {
  local status=$1 text=$2
  shift 2
  set +e
  "$@" > "$work/out.txt" 2>&1
  local got=$?
  set -e
  [[ $got == "$status" ]] || fail "exit $got, not $status: $* ($(cat "$work/out.txt"))"
  grep -q -- "$text" "$work/out.txt" || fail "no '$text' in: $(cat "$work/out.txt")"
  [[ ! -e "$work/bad.h5" ]] || fail "a failed run wrote its output"
}
expect 2 "--init: 'dfc' is neither" "$dexsynth" generate --hand "$hand" --object sphere:0.04 --init dfc --out "$work/bad.h5"
expect 2 "does not exist" "$dexsynth" generate --hand "$hand" --object sphere:0.04 --init dro:/no/model.pt \
  --out "$work/bad.h5"
expect 1 "$work/data/run.json" "$dexsynth" generate --hand "$hand" --object sphere:0.04 \
  --init "dro:$work/data/run.json" --out "$work/bad.h5"
echo "test_network_init: passed"
