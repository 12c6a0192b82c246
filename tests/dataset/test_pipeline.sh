#!/usr/bin/env bash
# dexsynth dataset build/filter from the command line: the same bytes on 1 thread, 2 threads, 2 shards
# (run at the same time) and mpirun -np 2; a build killed with SIGKILL at several moments and started
# again ends with the same file; an unwritable output and an unknown --weight fail at once.
# Usage: test_pipeline.sh DEXSYNTH HAND_URDF WORK_DIR WITH_MPI(ON|OFF)
set -euo pipefail
dexsynth=$1 hand=$2 work=$3 with_mpi=${4:-OFF}
rm -rf "$work"
mkdir -p "$work"
common=(--hand "$hand" --objects builtin:3 --objects cylinder:0.025,0.08 --grasps-per-object 9 --chunk-size 4
        --seed 5 --quiet)
fail() { echo "test_pipeline: FAIL: $*" >&2; exit 1; }

"$dexsynth" dataset build "${common[@]}" --threads 1 --out "$work/t1" > /dev/null
"$dexsynth" dataset build "${common[@]}" --threads 2 --out "$work/t2" > /dev/null
cmp "$work/t1/grasps.h5" "$work/t2/grasps.h5" || fail "1 thread and 2 threads differ"
"$dexsynth" dataset build "${common[@]}" --threads 1 --shard 0/2 --out "$work/s" > /dev/null &
"$dexsynth" dataset build "${common[@]}" --threads 1 --shard 1/2 --out "$work/s" > /dev/null
wait
cmp "$work/t1/grasps.h5" "$work/s/grasps.h5" || fail "2 shards and 1 process differ"
if [[ "$with_mpi" == ON || "$with_mpi" == 1 || "$with_mpi" == TRUE ]]; then
  # Under ASan (scripts/sanitize.sh) the ranks' leak check is off: Open MPI's components leak at exit and
  # are unloaded before the check, so their frames read <unknown module> and no suppression can name them
  # (docs/RELIABILITY.md). Only these ranks go unchecked: the one-process and shard runs above check the same code.
  OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_plm=isolated OMPI_MCA_btl=self,vader \
    ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 mpirun --oversubscribe -np 2 "$dexsynth" dataset build "${common[@]}" --threads 1 --out "$work/mpi" > /dev/null
  cmp "$work/t1/grasps.h5" "$work/mpi/grasps.h5" || fail "mpirun -np 2 and 1 process differ"
  echo "test_pipeline: mpirun -np 2 gives the same bytes"
elif [[ "${CI:-}" == true ]]; then
  fail "built without MPI (DEXSYNTH_WITH_MPI=$with_mpi): in CI the mpirun identity must be tested, not skipped"
else
  echo "test_pipeline: built without MPI, mpirun identity not tested"
fi

# The filter: 1 process and 2 shards give the same file.
"$dexsynth" dataset filter --in "$work/t1/grasps.h5" --out "$work/t1/kept.h5" --part-size 4 --quiet > /dev/null
"$dexsynth" dataset filter --in "$work/t1/grasps.h5" --out "$work/t1/kept2.h5" --part-size 4 --shard 0/2 --quiet > /dev/null
"$dexsynth" dataset filter --in "$work/t1/grasps.h5" --out "$work/t1/kept2.h5" --part-size 4 --shard 1/2 --quiet > /dev/null
cmp "$work/t1/kept.h5" "$work/t1/kept2.h5" || fail "filter: 2 shards and 1 process differ"

# Kill -9 at several moments, then finish: the same bytes as an uninterrupted run.
slow=(--hand "$hand" --objects builtin:6 --grasps-per-object 24 --chunk-size 2 --seed 9 --explore-steps 3000
      --threads 2 --quiet)
"$dexsynth" dataset build "${slow[@]}" --out "$work/reference" > /dev/null
for kill_after in 3 20 45; do
  "$dexsynth" dataset build "${slow[@]}" --out "$work/killed" > /dev/null &
  pid=$!
  while kill -0 "$pid" 2> /dev/null && [[ $(find "$work/killed/chunks" -name '*.h5' 2> /dev/null | wc -l) -lt $kill_after ]]; do
    sleep 0.02
  done
  kill -9 "$pid" 2> /dev/null || true
  wait "$pid" 2> /dev/null || true
  echo "test_pipeline: killed after $(find "$work/killed/chunks" -name '*.h5' | wc -l) chunks"
done
[[ -f "$work/killed/grasps.h5" ]] && fail "the killed run should not have finished (make it slower)"
"$dexsynth" dataset build "${slow[@]}" --out "$work/killed" > /dev/null
cmp "$work/reference/grasps.h5" "$work/killed/grasps.h5" || fail "killed and resumed run differs"
leftovers=$(find "$work/killed" -name '*.tmp-*' | wc -l)
[[ "$leftovers" -eq 0 ]] || fail "$leftovers temporary files of killed processes left after the resume"

# An unwritable output fails at once, with the reason.
if "$dexsynth" dataset build "${common[@]}" --out /proc/dexsynth-not-writable 2> "$work/error.txt"; then
  fail "an unwritable output was accepted"
fi
grep -q "cannot be created\|not writable" "$work/error.txt" || fail "unclear error: $(cat "$work/error.txt")"
# A misspelt energy weight is refused with the terms it could have meant.
if "$dexsynth" dataset build "${common[@]}" --weight force_closure_rnak=10 --out "$work/w" 2> "$work/error.txt"; then
  fail "an unknown --weight term was accepted"
fi
grep -q "unknown term 'force_closure_rnak'.*force_closure_rank" "$work/error.txt" ||
  fail "unclear error: $(cat "$work/error.txt")"
echo "test_pipeline: all checks passed"
