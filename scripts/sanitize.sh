#!/usr/bin/env bash
# The test suite under sanitizers (docs/RELIABILITY.md).
#   asan: build-asan/, -fsanitize=address,undefined (UB aborts; leaks reported at exit), every test.
#   tsan: build-tsan/, -fsanitize=thread, the multi-threaded tests: synthesize (test_synthesis), validate_batch
#         (test_sim), and dataset build/filter on 2 threads (dataset_pipeline_resume_and_identity).
# Usage: scripts/sanitize.sh asan|tsan [CTEST_REGEX [TARGET...]]
#   CTEST_REGEX: run only the tests it matches (ctest -R); TARGET...: build only those (default: what the
#   selected tests need: every test binary and the dexsynth program). On the project's 2-core machine a
#   full ASan build takes well over 20 minutes: build in steps (the script resumes where ninja stopped).
set -euo pipefail
kind=${1:?usage: scripts/sanitize.sh asan|tsan [CTEST_REGEX [TARGET...]]}
shift
root=$(cd "$(dirname "$0")/.." && pwd)
assets=${DEXSYNTH_ASSETS:-$root/../shared/assets}
export DEXSYNTH_ASSETS=$(cd "$assets" && pwd)
case $kind in
  asan)
    flags="-O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=undefined"
    regex=${1:-.}
    ;;
  tsan)
    flags="-O1 -g -fno-omit-frame-pointer -fsanitize=thread"
    regex=${1:-'WhateverTheThreadCount|^dataset_pipeline_resume_and_identity$'}
    ;;
  *) echo "sanitize.sh: unknown kind '$kind' (expected asan or tsan)" >&2; exit 2 ;;
esac
[[ $# -gt 0 ]] && shift
targets=("$@")
out=$root/build-$kind
launcher=()
command -v ccache > /dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
if [[ ! -f $out/build.ninja ]]; then
  mkdir -p "$out"
  # No Python module: an instrumented extension cannot load into the uninstrumented /usr/bin/python3 (the
  # sanitizer runtime must come first in the process); its C++ underneath is what the other tests cover.
  cmake -S "$root" -B "$out" -G Ninja -DCMAKE_BUILD_TYPE=None "${launcher[@]}" -DDEXSYNTH_BUILD_BENCHMARKS=OFF \
    -DDEXSYNTH_WITH_PYTHON=OFF -DDEXSYNTH_TEST_TIMEOUT=3000 \
    -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="${flags#-O1 -g }" -DCMAKE_SHARED_LINKER_FLAGS="${flags#-O1 -g }" \
    > "$out/configure.log" 2>&1 || { tail -20 "$out/configure.log"; exit 1; }
fi
cmake "$out" -DDEXSYNTH_TEST_TIMEOUT=3000 > /dev/null  # trees configured before the option existed
ninja -C "$out" "${targets[@]}"

# Suppressions, each with its reason (none are needed for dexsynth's own code).
supp=$out/suppressions
mkdir -p "$supp"
cat > "$supp/lsan.txt" << 'SUPP'
# Third-party leaks, not dexsynth's (each reproduced or traced to the library's own frames):
# - assimp 5.2.5 leaks the meshes of an import that fails (an OBJ face with a bad index, an STL number that
#   does not parse): reproduced with Assimp::Importer::ReadFile alone on tests/reliability/regressions/.
leak:libassimp.so
# - HDF5 1.10.8 leaks the strings it converted when H5Aread of a variable-length string attribute fails
#   part-way on a corrupt file (tests/reliability/regressions/hdf5_vlen_attribute_leak.h5): every frame
#   of the allocation is inside libhdf5, and dexsynth reclaims whatever the failed read handed back. HDF5
#   is built without frame pointers, so the stack ends at the library and only the library can be named:
#   this also hides a leak of HDF5 objects dexsynth would forget to close (none is known).
leak:libhdf5_serial.so
# - OpenMPI/hwloc keep their topology caches until exit (never freed by MPI_Finalize).
leak:libhwloc
leak:libopen-pal
leak:libmpi
SUPP
cat > "$supp/tsan.txt" << 'SUPP'
# TBB's scheduler is not built with TSan: its own synchronisation (futex-based task arenas, the
# concurrent_monitor) is invisible to TSan, which then reports the hand-off of tasks between workers as
# races. These frames are TBB's internals, not dexsynth's data.
race:libtbb.so
called_from_lib:libtbb.so
SUPP
# allocator_may_return_null: HDF5 asks malloc for sizes read from a corrupt file and handles the NULL
# (tests/reliability/regressions/hdf5_huge_metadata_allocation.h5, docs/RELIABILITY.md); ASan would abort.
# max_allocation_size_mb: the string-reading child of io/src/global_heap_check.cpp caps its address space
# in normal builds only (ASan's shadow memory needs it); without a cap here, strings whose references claim
# gigabytes were zeroed for 110 s (ReaderRegressions.StringReferencesClaimingGigabytesAreRefusedQuickly).
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1:allocator_may_return_null=1:max_allocation_size_mb=1024
export LSAN_OPTIONS=suppressions=$supp/lsan.txt:print_suppressions=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export TSAN_OPTIONS=suppressions=$supp/tsan.txt:halt_on_error=1:second_deadlock_stack=1
cd "$out"
find "$out/tests" -name '*\[[0-9]*\]_tests.cmake' -delete 2> /dev/null || true
ctest -R "$regex" --output-on-failure --timeout 1500
