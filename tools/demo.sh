#!/usr/bin/env bash
# Sets everything up and runs the main job on a bundled sample: normalizes
# samples/fandisk.off at L0 = 2x, C_MAX = 0.1% and writes the mesh, its stats
# and its histogram to out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)" --target meshres
mkdir -p out
./build/meshres normalize samples/fandisk.off -o out/fandisk_normalized.ply \
  --resolution 2x --max-shape-change 0.1% --histogram out/fandisk_normalized.svg
./build/meshres stats out/fandisk_normalized.ply --ref samples/fandisk.off --json > out/fandisk_normalized.json
echo "wrote out/fandisk_normalized.ply, out/fandisk_normalized.json, out/fandisk_normalized.svg"
