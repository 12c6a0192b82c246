#!/usr/bin/env bash
# Fuzzes the readers of user files with libFuzzer (fuzz/, docs/RELIABILITY.md): configures build-fuzz/
# with clang++ and -fsanitize=fuzzer-no-link,address,undefined (UB aborts, leaks are reported), builds the
# targets, seeds each corpus from the project's assets/, the shared assets ($DEXSYNTH_ASSETS, read in
# place, never copied into the repository) and files the program writes (grasp, results, matrix files of
# tests/reliability/make_bad_inputs.sh, made with build/apps/dexsynth), runs each target for SECONDS and
# reports executions, corpus size and findings. A finding's input is kept in build-fuzz/artifacts/TARGET/.
# Usage: scripts/fuzz.sh SECONDS [TARGET...]   (default: every target; SECONDS 0: build and seed only).
# On 2 cores: build once (SECONDS 0), then two invocations with disjoint TARGETs side by side.
set -euo pipefail
seconds=${1:?usage: scripts/fuzz.sh SECONDS [TARGET...]}
shift
root=$(cd "$(dirname "$0")/.." && pwd)
out=$root/build-fuzz
all=(fuzz_urdf fuzz_mesh_obj fuzz_mesh_stl fuzz_mesh_ply fuzz_grasp_file fuzz_table fuzz_dro_matrix)
targets=("$@")
[[ $# -gt 0 ]] || targets=("${all[@]}")
assets=${DEXSYNTH_ASSETS:-$root/../shared/assets}
flags="-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)

if [[ ! -f $out/build.ninja ]]; then
  mkdir -p "$out"
  cmake -S "$root" -B "$out" -G Ninja -DCMAKE_BUILD_TYPE=None -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang \
    "${launcher[@]}" -DDEXSYNTH_FUZZ=ON -DDEXSYNTH_BUILD_TESTS=OFF -DDEXSYNTH_BUILD_BENCHMARKS=OFF \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
    > "$out/configure.log" 2>&1 || { tail -20 "$out/configure.log"; exit 1; }
fi
ninja -C "$out" "${targets[@]}"

# --- seed corpora (made afresh by each invocation in its own temporary folder, so that two invocations with
# different targets can run at once; what the fuzzer added before is kept in corpus/TARGET/) ---
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
seeds=$work/seeds
mkdir -p "$seeds"/{urdf,obj,stl,ply,h5,dro}
cp "$root"/assets/demo_hand/*.urdf "$seeds/urdf/"
if [[ -d $assets/hands ]]; then
  find "$assets/hands" -name '*.urdf' -size -200k | while read -r f; do ln -sf "$f" "$seeds/urdf/$(basename "$(dirname "$f")")-$(basename "$f")"; done
  # Small meshes only: libFuzzer mutates best below a few tens of kB.
  # sed, not head: head leaves early and sort dies of SIGPIPE, which pipefail makes the script's exit (141).
  find "$assets" -name '*.stl' -size -40k | sort | sed -n 1,40p | while read -r f; do ln -sf "$f" "$seeds/stl/$(echo "$f" | md5sum | head -c 12).stl"; done
  find "$assets" -name '*.obj' -size -60k | sort | sed -n 1,20p | while read -r f; do ln -sf "$f" "$seeds/obj/$(echo "$f" | md5sum | head -c 12).obj"; done
else
  echo "fuzz: no shared assets at $assets (set DEXSYNTH_ASSETS): seeds from the project only"
fi
dexsynth=${DEXSYNTH:-$root/build/apps/dexsynth}
if [[ -x $dexsynth ]]; then
  bash "$root/tests/reliability/make_bad_inputs.sh" "$dexsynth" "$root/assets/demo_hand/demo_hand.urdf" "$work/in" > /dev/null
  "$dexsynth" validate --hand "$root/assets/demo_hand/demo_hand.urdf" --object sphere:0.03 --in "$work/in/good.h5" \
    --out "$work/in/results.h5" > /dev/null
  cp "$work"/in/*.urdf "$seeds/urdf/"
  cp "$work"/in/*.obj "$seeds/obj/"
  cp "$work"/in/*.stl "$seeds/stl/"
  cp "$work"/in/*.ply "$seeds/ply/"
  cp "$work"/in/*.h5 "$seeds/h5/"
  # fuzz_dro_matrix: the first byte picks .npy (odd) or .h5 (even).
  for f in "$work"/in/*.npy; do { printf '\x01'; cat "$f"; } > "$seeds/dro/$(basename "$f")"; done
  for f in "$work"/in/matrices*.h5; do { printf '\x00'; cat "$f"; } > "$seeds/dro/$(basename "$f")"; done
else
  echo "fuzz: no $dexsynth (build it, or set DEXSYNTH): no grasp, results or matrix seeds"
fi
# PLY: none among the assets; cubes in ASCII, binary little-endian and (with extras) big-endian.
/usr/bin/python3 - "$seeds/ply" << 'PY'
import sys, struct
v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
f = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
head = "ply\nformat %s 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\n" \
       "element face 6\nproperty list uchar int vertex_indices\nend_header\n"
with open(sys.argv[1] + "/cube_ascii.ply", "w") as out:
    out.write(head % "ascii" + "".join("%g %g %g\n" % p for p in v) + "".join("4 %d %d %d %d\n" % q for q in f))
with open(sys.argv[1] + "/cube_binary.ply", "wb") as out:
    out.write((head % "binary_little_endian").encode())
    for p in v: out.write(struct.pack("<3f", *p))
    for q in f: out.write(struct.pack("<B4i", 4, *q))
# Big-endian doubles, with properties and an element the reader must read past.
extra = "ply\nformat binary_big_endian 1.0\ncomment seed\nelement vertex 8\nproperty double x\nproperty uchar red\n" \
        "property double y\nproperty double z\nelement edge 1\nproperty ushort a\nproperty ushort b\n" \
        "element face 6\nproperty list uchar float texcoord\nproperty list ushort uint vertex_indices\nend_header\n"
with open(sys.argv[1] + "/cube_big_endian.ply", "wb") as out:
    out.write(extra.encode())
    for p in v: out.write(struct.pack(">dBdd", p[0], 200, p[1], p[2]))
    out.write(struct.pack(">HH", 0, 1))
    for q in f: out.write(struct.pack(">B2fH4I", 2, 0.5, 0.25, 4, *q))
PY
seed_dir() {
  case $1 in
    fuzz_urdf) echo urdf ;; fuzz_mesh_obj) echo obj ;; fuzz_mesh_stl) echo stl ;; fuzz_mesh_ply) echo ply ;;
    fuzz_grasp_file | fuzz_table) echo h5 ;; fuzz_dro_matrix) echo dro ;;
  esac
}

# Leak suppressions, each with its reason; none is for dexsynth's code.
cat > "$out/lsan.txt" << 'SUPP'
# assimp 5.2.5 (Debian) leaks the meshes of an import that fails (an OBJ face with a bad index, an STL
# number that does not parse): reproduced with assimp alone (Importer::ReadFile on the inputs kept in
# tests/reliability/regressions/, nothing of dexsynth). dexsynth reports those files as unreadable.
leak:libassimp.so
# HDF5 1.10.8 leaks the strings it converted when H5Aread of a variable-length string attribute fails on a
# corrupt file (tests/reliability/regressions/hdf5_vlen_attribute_leak.h5); its frames end inside libhdf5
# (no frame pointers there), so only the library can be named.
leak:libhdf5_serial.so
SUPP
export LSAN_OPTIONS=suppressions=$out/lsan.txt:print_suppressions=0
# HDF5 asks malloc for sizes read from the file (a metadata entry of 0x2525252500000158 bytes, found by
# fuzz_grasp_file: tests/reliability/regressions/hdf5_huge_metadata_allocation.h5) and reports a NULL as
# an error, which dexsynth turns into "not an HDF5 file"; ASan would abort on the request instead.
# A corrupt string reference makes HDF5 allocate and zero what it claims (gigabytes; fuzz_table and
# fuzz_grasp_file timed out on it in round 8): the normal build's string-reading child has 256 MiB plus 16
# bytes per byte of the file more address space than it started with, at most 1 GiB
# (io/src/global_heap_check.cpp); under ASan no request above 1 GiB is granted either.
export ASAN_OPTIONS=allocator_may_return_null=1:max_allocation_size_mb=1024
# The same cache asks for up to 4 GB of address space for an entry a corrupt superblock claims (fuzz_table,
# fuzz_dro_matrix: tests/reliability/regressions/hdf5_4gb_*.h5), then fails to read it: the normal build
# refuses those files at a peak of 78 MB resident. So a single allocation may reach 8 GB (-malloc_limit_mb)
# while the resident size stays capped at 3 GB (-rss_limit_mb): real growth is still a finding.
export UBSAN_OPTIONS=print_stacktrace=1

[[ $seconds -gt 0 ]] || exit 0
status=0
for target in "${targets[@]}"; do
  corpus=$out/corpus/$target artifacts=$out/artifacts/$target/
  mkdir -p "$corpus" "$artifacts"
  log=$out/$target.log
  set +e
  (cd "$out" && timeout $((seconds + 120)) "$out/fuzz/$target" -max_total_time="$seconds" -timeout=20 \
     -rss_limit_mb=3000 -malloc_limit_mb=8192 -max_len=65536 -print_final_stats=1 -artifact_prefix="$artifacts" \
     "$corpus" "$seeds/$(seed_dir "$target")") > "$log" 2>&1
  result=$?
  set -e
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  found=$(find "$artifacts" -type f | wc -l)
  echo "fuzz: $target: ${seconds} s, ${runs:-?} runs, corpus $(find "$corpus" -type f | wc -l) files, exit $result, $found findings in $artifacts"
  if [[ $result != 0 || $found != 0 ]]; then
    status=1
    { grep -m3 -E "ERROR: |CHECK failed|runtime error|not an InputError|SUMMARY" "$log" || true; } | sed 's/^/  /'
  fi
done
exit $status
