#!/usr/bin/env bash
# run_consumer_test.sh BUILD_DIR: installs the already-built raslam in BUILD_DIR into a temporary
# prefix, then configures, builds and runs tests/install/consumer against that prefix only.
# Proves that find_package(raslam) and raslam::raslam work for a project outside the tree.
set -euo pipefail

if [ $# -ne 1 ] || [ ! -f "$1/CMakeCache.txt" ]; then
  echo "usage: $0 BUILD_DIR (a configured and built raslam build tree)" >&2
  exit 2
fi
build=$1
consumer="$(cd "$(dirname "$0")" && pwd)/consumer"
work=$(mktemp -d "${TMPDIR:-/tmp}/raslam-install-test.XXXXXX")
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"

echo "-- installing $build into $prefix"
cmake --install "$build" --prefix "$prefix" >"$work/install.log" || { cat "$work/install.log" >&2; exit 1; }

echo "-- configuring the consumer"
generator=()
if generator_name=$(sed -n 's/^CMAKE_GENERATOR:INTERNAL=//p' "$build/CMakeCache.txt") && [ -n "$generator_name" ]; then
  generator=(-G "$generator_name")
fi
build_type=$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")
cmake -S "$consumer" -B "$work/consumer" "${generator[@]}" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE="${build_type:-Release}" >"$work/configure.log" 2>&1 ||
  { cat "$work/configure.log" >&2; exit 1; }
found=$(sed -n "s/^raslam_DIR:[A-Z]*=//p" "$work/consumer/CMakeCache.txt")
case "$found" in
  "$prefix"/*) echo "-- found raslam in $found" ;;
  *) echo "the consumer found raslam in '$found', not in the test prefix $prefix" >&2; exit 1 ;;
esac

echo "-- building the consumer"
cmake --build "$work/consumer" >"$work/build.log" 2>&1 || { cat "$work/build.log" >&2; exit 1; }

echo "-- running the consumer"
"$work/consumer/raslam_consumer"
