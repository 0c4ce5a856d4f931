#!/usr/bin/env bash
# Installs the build dependencies, builds confmap (Release, -O3) and runs every test with CTest.
#   --quick  only the tests labelled `unit` (no end-to-end runs, real data, ROS, Python or fuzzing)
# Tests on ../shared (label `real`) skip, naming the missing folder, where it is absent;
# CONFMAP_REAL_DATA_DIR and CONFMAP_RAFT_REFERENCE_DIR in the environment point them elsewhere.
set -euo pipefail
cd "$(dirname "$0")/.."
labels=()
case "${1:-}" in
  "") ;;
  --quick) labels=(-L unit) ;;
  *) echo "usage: scripts/test.sh [--quick]" >&2; exit 2 ;;
esac
bash scripts/install-deps.sh
jobs=$(nproc)
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$jobs"
ctest --test-dir build --output-on-failure -j"$jobs" "${labels[@]}"
