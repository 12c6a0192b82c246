#!/usr/bin/env bash
# Configures and builds dexsynth into build/ (Release, Ninja). Extra arguments go to CMake's configure step.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$root/build" --parallel "${DEXSYNTH_BUILD_JOBS:-$(nproc)}"
