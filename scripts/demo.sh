#!/usr/bin/env bash
# Sets up a fresh Debian machine (packages, Release build) and runs the main job: confmap demo,
# a simulated tank lap mapped with per-voxel confidence. Output folder: $1 (default confmap_demo).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target confmap_cli
./build/apps/confmap demo --out "${1:-confmap_demo}"
