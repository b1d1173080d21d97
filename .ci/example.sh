#!/usr/bin/env bash
# CI path of the plugin authors' kit: install kinfuse into a temporary prefix, build the
# out-of-tree example (examples/csv_plugin) against it, and run `kinfuse conformance` on the
# example from the installed prefix: first through KINFUSE_PLUGIN_PATH on the example's build,
# then installed by its own install rules (kinfuse_add_plugin) into the prefix and found there.
#
#   .ci/example.sh [BUILD_DIR]
# With BUILD_DIR (an existing, configured kinfuse build tree), that tree is built and installed;
# without, kinfuse is configured and built in a temporary directory first. Exits non-zero on
# any failure.
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
work=$(mktemp -d "${TMPDIR:-/tmp}/kinfuse-example.XXXXXX")
trap 'rm -rf "$work"' EXIT
jobs=${KINFUSE_JOBS:-2}
export CCACHE_BASEDIR="$here"

if [[ $# -ge 1 ]]; then
  build=$(cd "$1" && pwd)
else
  build="$work/kinfuse-build"
  cmake -S "$here" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DKINFUSE_BUILD_TESTS=OFF -DKINFUSE_BUILD_BENCHMARKS=OFF >/dev/null
fi
prefix="$work/prefix"

echo "== building and installing kinfuse from $build into $prefix"
cmake --build "$build" -j "$jobs" >/dev/null
cmake --install "$build" --prefix "$prefix" >/dev/null

echo "== building the example against the installed package"
cmake -S "$here/examples/csv_plugin" -B "$work/example-build" -G Ninja \
  -DCMAKE_PREFIX_PATH="$prefix" >/dev/null
cmake --build "$work/example-build" >/dev/null

echo "== kinfuse conformance example_csv (installed tool, KINFUSE_PLUGIN_PATH=example build)"
export KINFUSE_PLUGIN_PATH="$work/example-build"
"$prefix/bin/kinfuse" conformance example_csv \
  --good "$here/examples/csv_plugin/data/walk_good.csv" \
  --malformed "$here/examples/csv_plugin/data/walk_malformed.csv"

echo "== the example's own test (ctest in the example build)"
ctest --test-dir "$work/example-build" --output-on-failure >/dev/null

echo "== installing the example into the kinfuse prefix: found with no search path set"
cmake --install "$work/example-build" --prefix "$prefix" >/dev/null
unset KINFUSE_PLUGIN_PATH
test -f "$prefix/share/kinfuse/docs/conventions.md"
"$prefix/bin/kinfuse" conformance example_csv \
  --good "$here/examples/csv_plugin/data/walk_good.csv" \
  --malformed "$here/examples/csv_plugin/data/walk_malformed.csv" >/dev/null
echo "example: OK"
