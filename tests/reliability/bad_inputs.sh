#!/bin/bash
# The dexsynth command line on the bad inputs of a table (bad_inputs.tsv): each must end with the table's
# exit status (2 usage, 1 data) within a time limit (no crash, no hang), print an error containing the
# table's substring, never print "internal error", and leave no output behind: neither the table's output
# path nor anything at all in the output folder $O (no partial or temporary file).
# Usage: bad_inputs.sh DEXSYNTH DEMO_HAND_URDF TABLE [ID...]   (IDs: run only those rows)
set -u
BIN=$1 DEMO=$2 TABLE=$3
shift 3
only=" $* "
HERE=$(cd "$(dirname "$0")" && pwd)
R=$HERE/regressions  # the inputs fuzzing found (kept, read-only)
W=$(mktemp -d)
RO=$W/read_only
mounted=
cleanup() { [[ -n $mounted ]] && umount "$mounted"; chmod -R u+w "$W" 2> /dev/null; rm -rf "$W"; }
trap cleanup EXIT
bash "$HERE/make_bad_inputs.sh" "$BIN" "$DEMO" "$W" || { echo "bad_inputs: FAIL: making the inputs failed"; exit 1; }
# A folder where no file can be created: read-only permissions, or (as root, who ignores them) a read-only
# tmpfs; where neither works, /proc.
mkdir -p "$RO"
chmod 555 "$RO"
if touch "$RO/probe" 2> /dev/null; then
  rm -f "$RO/probe"
  if mount -t tmpfs -o ro,size=64k tmpfs "$RO" 2> /dev/null; then mounted=$RO; else RO=/proc; fi
fi
O=$W/out
failures=0 cases=0
while IFS=$'\t' read -r id status want nofile cmd; do
  [[ -z $id || $id == \#* ]] && continue
  [[ $only != "  " && $only != *" $id "* ]] && continue
  cases=$((cases + 1))
  rm -rf "$O" && mkdir -p "$O"
  eval "nofile=\"$nofile\" want=\"$want\""
  eval "timeout 120 $cmd" > "$W/stdout" 2> "$W/stderr"
  got=$?
  problems=()
  [[ $got == "$status" ]] || problems+=("exit status $got, expected $status")
  grep -qF -- "$want" "$W/stderr" || problems+=("message lacks '$want'")
  grep -q "internal error" "$W/stderr" && problems+=("an internal error, not a clear one")
  [[ $nofile != - && -e $nofile ]] && problems+=("$nofile was written")
  left=$(find "$O" -mindepth 1 | head -3)
  [[ -n $left ]] && problems+=("left in the output folder: $left")
  if [[ ${#problems[@]} -gt 0 ]]; then
    failures=$((failures + 1))
    echo "FAIL $id: $(IFS=';'; echo "${problems[*]}")"
    echo "  command: $cmd"
    echo "  stderr: $(head -c 600 "$W/stderr")"
  else
    echo "ok   $id: $(head -n 1 "$W/stderr" | head -c 300)"
  fi
done < "$TABLE"
echo "bad_inputs: $cases cases, $failures failures"
[[ $cases -gt 0 && $failures == 0 ]]
