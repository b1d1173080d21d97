#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with the given preset (default
# release; also debug, asan) and runs the whole test suite with CTest.
set -euo pipefail
preset=${1:-release}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
tools/install-deps.sh
export CCACHE_BASEDIR="$here"
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j "$(nproc)"
ctest --preset "$preset" -j "$(nproc)"
