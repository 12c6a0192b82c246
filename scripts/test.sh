#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Tests on real hands and objects read
# DEXSYNTH_ASSETS (default: ../shared/assets beside the checkout) and fail when it is absent.
# Fails too when a test named in tests/expected_tests.txt is not found (a test list that shrank, for
# example parameterised tests over assets that were not there); `--update-test-list` rewrites that file
# from the tests found, after a change that adds or removes tests on purpose.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
update_list=false
case "${1:-}" in
  --update-test-list) update_list=true ;;
  "") ;;
  *) echo "test.sh: unknown option '$1' (expected --update-test-list)" >&2; exit 2 ;;
esac
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
if [[ ! -d "$assets/hands" ]]; then
  echo "test.sh: DEXSYNTH_ASSETS='$assets' has no hands/ folder; point it at the shared assets" >&2
  exit 1
fi
# Absolute: the tests run from inside build/.
export DEXSYNTH_ASSETS="$(cd "$assets" && pwd)"
"$root/scripts/install-deps.sh" --tests
"$root/scripts/build.sh"
cd "$root/build"
expected="$root/tests/expected_tests.txt"
# The learned network's tests exist only in a build with libtorch (DEXSYNTH_WITH_TORCH, on where
# libtorch-dev is installed): they have their own list, expected only there.
expected_torch="$root/tests/expected_tests_torch.txt"
# GoogleTest lists are cached per binary: list again in this environment (DEXSYNTH_ASSETS).
find "$root/build/tests" -name '*\[[0-9]*\]_tests.cmake' -delete
# Names only: a parameterised test's listing ends in "# GetParam() = ..." with paths of this checkout.
list_tests() { (cd "$1" && ctest -N | sed -n 's/^ *Test *#[0-9]*: *//p' | sed 's/ *# GetParam() = .*$//' | sort); }
found=$(list_tests "$root/build")
with_torch=false
grep -q '^DEXSYNTH_WITH_TORCH:BOOL=ON' "$root/build/CMakeCache.txt" && with_torch=true
if $update_list; then
  if $with_torch; then
    list_tests "$root/build/tests/learning" > "$expected_torch"
    comm -23 <(echo "$found") "$expected_torch" > "$expected"
  else
    echo "$found" > "$expected"
  fi
  echo "test.sh: $(echo "$found" | wc -l) test names written to tests/expected_tests*.txt"
fi
wanted=$(if $with_torch; then cat "$expected" "$expected_torch"; else cat "$expected"; fi | sort)
missing=$(comm -23 <(echo "$wanted") <(echo "$found"))
if [[ -n "$missing" ]]; then
  echo "test.sh: $(echo "$missing" | wc -l) of the $(echo "$wanted" | wc -l) expected tests (tests/expected_tests*.txt)" \
    "were not found (found $(echo "$found" | wc -l)):" >&2
  echo "$missing" | head -20 | sed 's/^/  /' >&2
  exit 1
fi
echo "test.sh: all $(echo "$wanted" | wc -l) expected tests found ($(echo "$found" | wc -l) in all; libtorch: $with_torch)"
ctest --output-on-failure --parallel "${DEXSYNTH_TEST_JOBS:-$(nproc)}"
