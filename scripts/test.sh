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
# GoogleTest lists are cached per binary: list again in this environment (DEXSYNTH_ASSETS).
find "$root/build/tests" -name '*\[[0-9]*\]_tests.cmake' -delete
# Names only: a parameterised test's listing ends in "# GetParam() = ..." with paths of this checkout.
found=$(ctest -N | sed -n 's/^ *Test *#[0-9]*: *//p' | sed 's/ *# GetParam() = .*$//' | sort)
if $update_list; then
  echo "$found" > "$expected"
  echo "test.sh: $(echo "$found" | wc -l) test names written to tests/expected_tests.txt"
fi
missing=$(comm -23 <(sort "$expected") <(echo "$found"))
if [[ -n "$missing" ]]; then
  echo "test.sh: $(echo "$missing" | wc -l) of the $(wc -l < "$expected") tests in tests/expected_tests.txt were" \
    "not found (found $(echo "$found" | wc -l)):" >&2
  echo "$missing" | head -20 | sed 's/^/  /' >&2
  exit 1
fi
echo "test.sh: all $(wc -l < "$expected") expected tests found ($(echo "$found" | wc -l) in all)"
ctest --output-on-failure --parallel "${DEXSYNTH_TEST_JOBS:-$(nproc)}"
