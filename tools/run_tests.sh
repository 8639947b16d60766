#!/usr/bin/env bash
# Installs what is missing, builds meshres and runs the whole test suite (the
# README's test command; on a fresh machine it needs nothing else).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/install_deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j"$(nproc)"
ctest --test-dir build --output-on-failure
