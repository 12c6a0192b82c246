#!/usr/bin/env bash
# Installs what is missing, builds, and runs every test. Tests on real hands and objects read
# DEXSYNTH_ASSETS (default: ../shared/assets beside the checkout) and fail when it is absent.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
assets="${DEXSYNTH_ASSETS:-$root/../shared/assets}"
if [[ ! -d "$assets/hands" ]]; then
  echo "test.sh: DEXSYNTH_ASSETS='$assets' has no hands/ folder; point it at the shared assets" >&2
  exit 1
fi
# Absolute: the tests run from inside build/.
export DEXSYNTH_ASSETS="$(cd "$assets" && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh"
cd "$root/build"
ctest --output-on-failure --parallel "${DEXSYNTH_TEST_JOBS:-$(nproc)}"
